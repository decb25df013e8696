#include "effects/crushing/crushing.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <unordered_map>

#include "core/domain.h"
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

events::Event grain_event(events::EventKind kind, std::int64_t id, const Vec3& x, double radius, double mass) {
  events::Event e;
  e.kind = kind;
  e.particle = id;
  e.x = x[0];
  e.y = x[1];
  e.z = x[2];
  e.radius = radius;
  e.mass = mass;
  return e;
}

// A candidate as it travels between processes (Crushing::everyones).
struct Travelling {
  double sigma_ch, fmax, ratio, x, y, z, radius, mass;
  std::int64_t id;
};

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
  // Appended particles: fragments take the strengths drawn as they were made; any other draws
  // its own.
  std::size_t k = 0;
  for (std::size_t q = strength_.size(); q < p.size(); ++q) {
    const bool made = k < fragment_strengths_.size() && fragment_strengths_[k].first == p.id[q];
    strength_.push_back(made ? fragment_strengths_[k++].second : new_strength(p.radius[q]));
  }
  fragment_strengths_.clear();
}

void Crushing::export_particle_data(const Particles& p, ParticleRecords& out) const {
  out = ParticleRecords{};
  out.words = 1;
  for (std::size_t q = 0; q < p.size(); ++q) out.add(p.id[q], &strength_[q]);
  for (const auto& [id, s] : fragment_strengths_) out.add(id, &s);
}

void Crushing::import_particle_data(const std::vector<double>& values) {
  strength_ = values;
  fragment_strengths_.clear();
}

std::vector<Crushing::Candidate> Crushing::everyones(const std::vector<Candidate>& mine) const {
  // Most steps crush nothing anywhere: one reduction says so, before any gather.
  double most = static_cast<double>(mine.size());
  domain_->max_over_processes(&most, 1);
  if (most == 0) return {};
  std::vector<char> bytes(mine.size() * sizeof(Travelling));
  for (std::size_t k = 0; k < mine.size(); ++k) {
    const Candidate& c = mine[k];
    const Travelling t{c.sigma_ch, c.fmax, c.ratio, c.x[0], c.x[1], c.x[2], c.radius, c.mass, c.id};
    std::memcpy(&bytes[k * sizeof t], &t, sizeof t);
  }
  const std::vector<char> all = domain_->all_gather(bytes);
  std::vector<Candidate> out;
  std::size_t m = 0;  // mine come in rank order among all, in their own order
  for (std::size_t at = 0; at + sizeof(Travelling) <= all.size(); at += sizeof(Travelling)) {
    Travelling t;
    std::memcpy(&t, &all[at], sizeof t);
    std::size_t slot = Candidate::npos;
    if (m < mine.size() && mine[m].id == t.id) slot = mine[m++].slot;
    out.push_back({slot, t.sigma_ch, t.fmax, t.ratio, t.id, Vec3(t.x, t.y, t.z), t.radius, t.mass});
  }
  return out;
}

void Crushing::after_step(World& w, StepChanges& changes, std::vector<events::Event>& out) {
  const Particles& p = w.particles;
  // This step's largest contact force of each grain, from the contact stage (reads_largest_normal_force).
  const std::vector<double>& fmax = w.contacts.largest_fn;
  if (fmax.size() != p.size())
    throw std::logic_error("Crushing::after_step: no largest contact forces for these particles (a step's contact stage fills them)");
  candidates_.clear();
  // Nearly every step crushes nothing: a branch-free pass (SIMD lanes) says whether any grain
  // breaks before the loop that collects them.
  const std::size_t owned = p.owned();  // a ghost is its owner's to break
  const double* __restrict f = fmax.data();
  const double* __restrict r = p.radius.data();
  const double* __restrict strength = strength_.data();
  int any = 0;
#pragma omp simd reduction(| : any)
  for (std::size_t q = 0; q < owned; ++q) any |= CrushCriterion::breaks(f[q], r[q], strength[q]);
  for (std::size_t q = 0; any && q < owned; ++q)
    if (CrushCriterion::breaks(f[q], r[q], strength[q])) {
      const double sigma_ch = CrushCriterion::characteristic_stress(f[q], r[q]);
      candidates_.push_back(Candidate::of(p, q, sigma_ch, f[q], sigma_ch / strength[q]));
    }
  if (domain_) candidates_ = everyones(candidates_);
  if (candidates_.empty()) return;
  std::sort(candidates_.begin(), candidates_.end(), [](const Candidate& a, const Candidate& b) {
    if (a.ratio != b.ratio) return a.ratio > b.ratio;
    return a.id < b.id;
  });
  break_grains(w, candidates_, changes, out);
}

void Crushing::break_grains(World& w, const std::vector<Candidate>& grains, StepChanges& changes,
                            std::vector<events::Event>& out) {
  if (grains.empty()) return;
  Particles& p = w.particles;
  const char* mode = crush_mode_name(settings_.mode);
  // Split across processes every process takes every crush (its random draws and totals), the
  // owner of the grain changes it, and the root logs it.
  const bool logs = !domain_ || domain_->root();
  // Where another process's grain is held here as a ghost (a softened grain's copies soften too).
  std::unordered_map<std::int64_t, std::size_t> ghost_at;
  const auto held_here = [&](std::int64_t id) {
    if (ghost_at.empty())
      for (std::size_t k = p.owned(); k < p.size(); ++k) ghost_at.emplace(p.id[k], k);
    const auto it = ghost_at.find(id);
    return it == ghost_at.end() ? Candidate::npos : it->second;
  };
  std::int64_t next_id = p.next_id;
  totals_.crushes += static_cast<std::int64_t>(grains.size());
  for (const Candidate& c : grains) {
    const std::size_t q = c.slot;
    const bool mine = q != Candidate::npos;
    if (logs) {
      events::Event crush = grain_event(events::EventKind::crush, c.id, c.x, c.radius, c.mass);
      crush.value = c.sigma_ch;
      crush.force = c.fmax;
      crush.mode = mode;
      out.push_back(crush);
    }

    if (settings_.mode == CrushMode::soften) {
      // Every copy of the grain softens, its ghosts' too: their contacts' springs follow.
      const std::size_t held = mine ? q : held_here(c.id);
      const double divisor = settings_.soften_ball_divisor();
      if (held != Candidate::npos) {
        p.kn[held] /= divisor;
        p.ks[held] /= divisor;
        p.status[held] = ParticleStatus::softened;
        strength_[held] = kNeverBreaks;
        if (!settings_.soften_keeps_bonds) {
          changes.released.push_back(held);
          changes.released_crush.push_back(static_cast<std::size_t>(&c - grains.data()));
        }
      }
      if (logs) {
        events::Event e = grain_event(events::EventKind::stiffness_reduce, c.id, c.x, c.radius, c.mass);
        e.value = divisor;
        out.push_back(e);
      }
      changes.springs = true;
      continue;
    }

    // remove and fragments: the grain leaves; its fragments are appended after the removals.
    changes.changed_somewhere = true;
    if (mine) changes.removed.push_back(q);
    if (logs) out.push_back(grain_event(events::EventKind::particle_remove, c.id, c.x, c.radius, c.mass));
    const double volume = sphere_volume(c.radius);
    if (settings_.mode == CrushMode::remove) {
      totals_.dust_mass += c.mass;
      totals_.dust_volume += volume;
      continue;
    }
    const double density = c.mass / volume;
    double kept_mass = 0, kept_volume = 0;
    for (const FragmentPlace& f : fragment_layout(c.radius, random_rotation(rotation_rng_))) {
      // The fragment as the new particle will be (Particles::add): its id the next, its place
      // the parent's plus the offset, its mass from its radius.
      const std::int64_t id = next_id++;
      const Vec3 at = c.x + f.offset;
      const double strength = new_strength(f.radius);
      if (mine) {
        ParticleSpec s;
        s.position = at;
        s.velocity = p.v[q] + p.w[q].cross(f.offset);  // the parent's rigid-body motion
        s.spin = p.w[q];
        s.radius = f.radius;
        s.density = density;
        s.kn = p.kn[q];
        s.ks = p.ks[q];
        s.friction = p.friction[q];
        s.material = p.material[q];
        s.status = ParticleStatus::fragment;
        s.id = id;
        changes.added.push_back(s);
        fragment_strengths_.emplace_back(id, strength);
      }
      if (logs) {
        events::Event e = grain_event(events::EventKind::fragment_insert, id, at, f.radius, sphere_mass(f.radius, density));
        e.other = c.id;
        out.push_back(e);
      }
      kept_volume += sphere_volume(f.radius);
      kept_mass += density * sphere_volume(f.radius);
      ++totals_.fragments_inserted;
    }
    totals_.dust_mass += c.mass - kept_mass;
    totals_.dust_volume += volume - kept_volume;
  }
  changes.next_id = next_id;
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

