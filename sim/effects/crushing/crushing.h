// Grain crushing as an effect (paper §3.2): after each step, every grain whose characteristic
// stress sigma_ch = F_max / D^2 (F_max its largest normal contact force, walls included, D its
// diameter) has reached its strength breaks, and becomes what the scene's mode says:
//   remove    - deleted (crushed to dust that leaves the simulation);
//   fragments - replaced by the 8 fragments of effects/crushing/fragments.h (47.2 % of its volume; the
//               rest is dust that leaves), which can break again down to the comminution limit;
//   soften    - its kn and ks are divided by a factor, its bonds are released (StepChanges::
//               released: every effect's release_particle), and it never breaks again.
// Several grains may reach their strength in one step: all of them break in that step, in
// decreasing order of sigma_ch / sigma_crush (ties by id). The criterion is evaluated on this
// step's forces for all grains before any of them breaks, so the order decides only the order
// of the events and of the random draws, not which grains break. Why all, not only the most
// critical: a one-crush-per-step rule would tie the crush rate to the time step (halving dt
// would double the possible crush rate), which no physical reading supports; PFC-style codes
// check every ball each cycle.
// Never breaking: grains whose centre starts within no_crush_end_zone_m of the bottom or top
// platen, softened grains, and any particle with radius below comminution_radius_m (it does
// not break at all, however high its load: the paper's reading, "so strong that they no
// longer fracture"). All three are a strength of +infinity. See docs/CRUSHING.md.
// Split across processes (core/domain.h), each process finds the candidates among its own grains
// and all of them are gathered (Domain::all_gather), so that every process takes the same
// crushes in the same order: each draws every random number (rotations, the fragments'
// strengths) and counts every total, the owner of a grain breaks it, and the root logs every
// event, from what the candidates carry.
#pragma once
#include <cstdint>
#include <limits>
#include <vector>

#include "core/effect.h"
#include "core/random.h"
#include "effects/crushing/crushing_settings.h"
#include "effects/crushing/strength.h"

namespace dem {

class Crushing final : public Effect {
 public:
  // A grain that met the criterion this step.
  struct Candidate {
    std::size_t slot;  // particle index; npos for another process's grain
    double sigma_ch;   // [Pa] F_max / D^2
    double fmax;       // [N]
    double ratio;      // sigma_ch / its strength (>= 1)
    // The grain as its events describe it.
    std::int64_t id;
    Vec3 x;            // [m]
    double radius;     // [m]
    double mass;       // [kg]
    static constexpr std::size_t npos = std::numeric_limits<std::size_t>::max();
    // Particle q of p as a candidate.
    static Candidate of(const Particles& p, std::size_t q, double sigma_ch, double fmax, double ratio) {
      return {q, sigma_ch, fmax, ratio, p.id[q], p.x[q], p.radius[q], p.mass[q]};
    }
  };
  // What the run table records at the end (docs/CRUSHING.md).
  struct Totals {
    std::int64_t crushes = 0;
    std::int64_t fragments_inserted = 0;
    std::int64_t end_zone_grains = 0;  // initial grains that can never break (end zones)
    double dust_mass = 0;    // [kg] mass that left the simulation: removed grains, fragments' dust
    double dust_volume = 0;  // [m^3] the same as solid volume
  };

  // Draws every grain's strength (in index order) from a stream seeded by `seed`; the end
  // zones are measured from the walls named "bottom" and "top" as they are now.
  Crushing(const CrushingSettings& settings, std::uint64_t seed, const World& world);
  // The strength of a grain that never breaks.
  static constexpr double kNeverBreaks = std::numeric_limits<double>::infinity();

  std::string name() const override;
  // Tests each grain's largest contact normal force of the step (Eq. 1), which the contact stage
  // keeps for it.
  bool reads_largest_normal_force() const override { return true; }
  void after_step(World& world, StepChanges& changes, std::vector<events::Event>& out) override;
  void on_particles_changed(World& world, const std::vector<std::int64_t>& remap) override;
  bool never_breaks(std::size_t q) const override { return q < strength_.size() && strength_[q] == kNeverBreaks; }
  void describe(std::ostream& out) const override;
  // The settings as run keys (crushing_mode, crushing_strength_Pa, ...) and the end-zone grains.
  void start_facts(RunFacts& facts) const override;
  // The totals: crushing_crushes, crushing_fragments_inserted, crushing_dust_mass_kg, ..._m3.
  void end_facts(RunFacts& facts) const override;
  // The per-particle strengths, both random streams and the totals.
  void save_state(StateWriter& out) const override;
  void load_state(StateReader& in, const World& w) override;
  // Across processes: the strengths travel with their grains.
  std::uint32_t particle_words() const override { return 1; }
  void export_particle_data(const Particles& p, ParticleRecords& out) const override;
  void import_particle_data(const std::vector<double>& values) override;
  void split_across(Domain* domain) override { domain_ = domain; }

  // Breaks these grains, in this order, as after_step does for the grains that met the
  // criterion: their events go to `out`, the particles they leave or become to `changes`
  // (Simulation::apply makes them so). Public so that tests can break a chosen grain.
  void break_grains(World& world, const std::vector<Candidate>& grains, StepChanges& changes,
                    std::vector<events::Event>& out);

  double strength(std::size_t slot) const { return strength_[slot]; }  // [Pa]; +inf: never breaks
  const CrushingSettings& settings() const { return settings_; }
  const Totals& totals() const { return totals_; }

 private:
  double new_strength(double radius);  // draws the strength of a new particle
  // Split across processes: every process's candidates, in the order all of them take.
  std::vector<Candidate> everyones(const std::vector<Candidate>& mine) const;

  CrushingSettings settings_;
  StrengthLaw law_;
  Random strength_rng_;              // strengths, one draw per particle in creation order
  Random rotation_rng_;              // fragments' orientations, three draws per crush
  std::vector<double> strength_;     // [Pa] per particle index; +inf never breaks
  std::vector<Candidate> candidates_;
  // The strengths of this step's fragments (of this process's grains), drawn in the order of
  // insertion as they are made, by id: they become the new particles' (on_particles_changed).
  std::vector<std::pair<std::int64_t, double>> fragment_strengths_;
  Totals totals_;
  Domain* domain_ = nullptr;  // split across processes: where the candidates are gathered
};

}  // namespace dem
