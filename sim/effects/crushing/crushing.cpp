#include "effects/crushing/crushing.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <ostream>
#include <stdexcept>

#include "core/number_text.h"
#include "core/sphere.h"
#include "core/state_io.h"
#include "effects/crushing/criterion.h"
#include "effects/crushing/fragments.h"
#include "log_manifest.h"
#include "measure/measurements.h"

namespace dem {

namespace run_key = events::run_key;

namespace {

// Independent streams from the scene seed, distinct from the sample generator's (which uses
// the seed itself).
std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t salt) { return Random(seed ^ salt).next(); }

events::Event grain_event(events::EventKind kind, const Particles& p, std::size_t q) {
  events::Event e;
  e.kind = kind;
  e.particle = p.id[q];
  e.x = p.x[q][0];
  e.y = p.x[q][1];
  e.z = p.x[q][2];
  e.radius = p.radius[q];
  e.mass = p.mass[q];
  return e;
}

}  // namespace

Crushing::Crushing(const CrushingSettings& s, std::uint64_t seed, const World& world)
    : settings_(s),
      law_{s.strength, s.weibull_modulus, s.weibull_reference_diameter},
      strength_rng_(stream_seed(seed, 0x6372757368535452ull)),   // "crushSTR"
      rotation_rng_(stream_seed(seed, 0x63727573685a524full)) {  // "crushROT"
  const Particles& p = world.particles;
  const Wall* bottom = nullptr;
  const Wall* top = nullptr;
  for (const Wall& w : world.walls) {
    if (w.name == "bottom") bottom = &w;
    if (w.name == "top") top = &w;
  }
  if (s.no_crush_end_zone > 0 && (!bottom || !top))
    throw std::invalid_argument("crushing: no_crush_end_zone_m needs walls named \"bottom\" and \"top\"");
  strength_.reserve(p.size());
  for (std::size_t q = 0; q < p.size(); ++q) {
    // Every grain draws, so the end zone's width does not change the other grains' strengths.
    double st = new_strength(p.radius[q]);
    if (s.no_crush_end_zone > 0) {
      const double z = p.x[q][bottom->axis];
      if (z - bottom->position <= s.no_crush_end_zone || top->position - z <= s.no_crush_end_zone) {
        if (std::isfinite(st)) ++totals_.end_zone_grains;
        st = kNeverBreaks;
      }
    }
    if (p.status[q] == ParticleStatus::softened) st = kNeverBreaks;
    strength_.push_back(st);
  }
}

std::string Crushing::name() const { return std::string("crushing(") + crush_mode_name(settings_.mode) + ")"; }

double Crushing::new_strength(double radius) {
  const double st = law_.draw(2 * radius, strength_rng_);
  return radius < settings_.comminution_radius ? kNeverBreaks : st;
}

void Crushing::on_particles_changed(World& world, const std::vector<std::int64_t>& remap) {
  const Particles& p = world.particles;
  if (!remap.empty()) {
    // Removals and/or a reordering: strengths follow their particles. The survivors take the
    // first slots (appended particles come after them).
    const auto survives = [](std::int64_t q) { return q >= 0; };
    const std::size_t kept = static_cast<std::size_t>(std::count_if(remap.begin(), remap.end(), survives));
    std::vector<double> moved(kept);
    for (std::size_t q = 0; q < remap.size(); ++q)
      if (remap[q] >= 0) moved[static_cast<std::size_t>(remap[q])] = strength_[q];
    strength_.swap(moved);
  }
  // Appended particles (fragments, in insertion order) draw their own strengths.
  for (std::size_t q = strength_.size(); q < p.size(); ++q) strength_.push_back(new_strength(p.radius[q]));
}

void Crushing::after_step(World& w, StepChanges& changes, std::vector<events::Event>& out) {
  const Particles& p = w.particles;
  max_normal_force(w, fmax_);
  candidates_.clear();
  for (std::size_t q = 0; q < p.size(); ++q)
    if (CrushCriterion::breaks(fmax_[q], p.radius[q], strength_[q])) {
      const double sigma_ch = CrushCriterion::characteristic_stress(fmax_[q], p.radius[q]);
      candidates_.push_back({q, sigma_ch, fmax_[q], sigma_ch / strength_[q]});
    }
  if (candidates_.empty()) return;
  std::sort(candidates_.begin(), candidates_.end(), [&](const Candidate& a, const Candidate& b) {
    if (a.ratio != b.ratio) return a.ratio > b.ratio;
    return p.id[a.slot] < p.id[b.slot];
  });
  break_grains(w, candidates_, changes, out);
}

void Crushing::break_grains(World& w, const std::vector<Candidate>& grains, StepChanges& changes,
                            std::vector<events::Event>& out) {
  if (grains.empty()) return;
  Particles& p = w.particles;
  const char* mode = crush_mode_name(settings_.mode);
  totals_.crushes += static_cast<std::int64_t>(grains.size());
  for (const Candidate& c : grains) {
    const std::size_t q = c.slot;
    events::Event crush = grain_event(events::EventKind::crush, p, q);
    crush.value = c.sigma_ch;
    crush.force = c.fmax;
    crush.mode = mode;
    out.push_back(crush);

    if (settings_.mode == CrushMode::soften) {
      const double divisor = settings_.soften_ball_divisor();
      p.kn[q] /= divisor;
      p.ks[q] /= divisor;
      p.status[q] = ParticleStatus::softened;
      strength_[q] = kNeverBreaks;
      events::Event e = grain_event(events::EventKind::stiffness_reduce, p, q);
      e.value = divisor;
      out.push_back(e);
      if (!settings_.soften_keeps_bonds) changes.released.push_back(q);
      changes.springs = true;
      continue;
    }

    // remove and fragments: the grain leaves; its fragments are appended after the removals.
    changes.removed.push_back(q);
    out.push_back(grain_event(events::EventKind::particle_remove, p, q));
    const double volume = sphere_volume(p.radius[q]);
    if (settings_.mode == CrushMode::remove) {
      totals_.dust_mass += p.mass[q];
      totals_.dust_volume += volume;
      continue;
    }
    const double density = p.mass[q] / volume;
    double kept_mass = 0, kept_volume = 0;
    for (const FragmentPlace& f : fragment_layout(p.radius[q], random_rotation(rotation_rng_))) {
      ParticleSpec s;
      s.position = p.x[q] + f.offset;
      s.velocity = p.v[q] + p.w[q].cross(f.offset);  // the parent's rigid-body motion
      s.spin = p.w[q];
      s.radius = f.radius;
      s.density = density;
      s.kn = p.kn[q];
      s.ks = p.ks[q];
      s.friction = p.friction[q];
      s.material = p.material[q];
      s.status = ParticleStatus::fragment;
      events::Event e;  // completed by Simulation::apply once the fragment exists
      e.kind = events::EventKind::fragment_insert;
      e.other = p.id[q];
      changes.added.push_back({s, out.size()});
      out.push_back(e);
      kept_volume += sphere_volume(f.radius);
      kept_mass += density * sphere_volume(f.radius);
      ++totals_.fragments_inserted;
    }
    totals_.dust_mass += p.mass[q] - kept_mass;
    totals_.dust_volume += volume - kept_volume;
  }
}

void Crushing::describe(std::ostream& out) const {
  const CrushingSettings& c = settings_;
  out << "crushing         mode " << crush_mode_name(c.mode) << ", strength " << c.strength << " Pa";
  if (c.weibull_modulus)
    out << " (Weibull sigma0, modulus " << *c.weibull_modulus << ", D0 " << c.weibull_reference_diameter << " m)";
  else
    out << " (uniform)";
  if (c.mode == CrushMode::soften)
    out << ", soften factor " << c.soften_factor << " of the " << soften_divides_name(c.soften_divides)
        << " stiffness (ball kn, ks / " << c.soften_ball_divisor() << "), bonds "
        << (c.soften_keeps_bonds ? "kept" : "deleted");
  out << ", comminution radius " << c.comminution_radius << " m, end zones " << c.no_crush_end_zone << " m ("
      << totals_.end_zone_grains << " grains never break)\n";
}

void Crushing::start_facts(RunFacts& f) const {
  const CrushingSettings& c = settings_;
  f.emplace_back(run_key::crushing_mode, crush_mode_name(c.mode));
  f.emplace_back(run_key::crushing_strength_Pa, exact_text(c.strength));
  f.emplace_back(run_key::crushing_strength_law, c.weibull_modulus ? "weibull" : "uniform");
  if (c.weibull_modulus) {
    f.emplace_back(run_key::crushing_weibull_modulus, exact_text(*c.weibull_modulus));
    f.emplace_back(run_key::crushing_weibull_reference_diameter_m, exact_text(c.weibull_reference_diameter));
  }
  if (c.mode == CrushMode::soften) {
    f.emplace_back(run_key::crushing_soften_factor, exact_text(c.soften_factor));
    f.emplace_back(run_key::crushing_soften_divides, soften_divides_name(c.soften_divides));
    f.emplace_back(run_key::crushing_soften_bonds, c.soften_keeps_bonds ? "keep" : "delete");
  }
  f.emplace_back(run_key::crushing_comminution_radius_m, exact_text(c.comminution_radius));
  f.emplace_back(run_key::crushing_no_crush_end_zone_m, exact_text(c.no_crush_end_zone));
  f.emplace_back(run_key::crushing_end_zone_grains, std::to_string(totals_.end_zone_grains));
}

void Crushing::end_facts(RunFacts& f) const {
  f.emplace_back(run_key::crushing_crushes, std::to_string(totals_.crushes));
  f.emplace_back(run_key::crushing_fragments_inserted, std::to_string(totals_.fragments_inserted));
  f.emplace_back(run_key::crushing_dust_mass_kg, exact_text(totals_.dust_mass));
  f.emplace_back(run_key::crushing_dust_volume_m3, exact_text(totals_.dust_volume));
}

template <class V, class T>
  requires std::is_same_v<std::remove_const_t<T>, Crushing::Totals>
void visit_state(V& v, T& t) {
  v(t.crushes), v(t.fragments_inserted), v(t.end_zone_grains), v(t.dust_mass), v(t.dust_volume);
}

void Crushing::save_state(StateWriter& out) const {
  out(strength_rng_.state());
  out(rotation_rng_.state());
  out(strength_);
  visit_state(out, totals_);
}

void Crushing::load_state(StateReader& in, const World& w) {
  std::uint64_t s_rng = 0, r_rng = 0;
  in(s_rng);
  in(r_rng);
  std::vector<double> strength;
  in(strength);
  in.require(strength.size() == w.particles.size(), "grain strengths for another particle count");
  for (double s : strength) in.require(s > 0, "a grain strength that is not positive");
  Totals t;
  visit_state(in, t);
  strength_rng_.set_state(s_rng);
  rotation_rng_.set_state(r_rng);
  strength_ = std::move(strength);
  totals_ = t;
}

}  // namespace dem

