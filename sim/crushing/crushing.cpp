#include "crushing/crushing.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/simulation.h"
#include "core/sphere.h"
#include "core/state_io.h"
#include "crushing/fragments.h"
#include "measure/measurements.h"

namespace dem {

namespace {

constexpr double kNever = std::numeric_limits<double>::infinity();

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
        st = kNever;
      }
    }
    if (p.status[q] == ParticleStatus::softened) st = kNever;
    strength_.push_back(st);
  }
}

std::string Crushing::name() const { return std::string("crushing(") + crush_mode_name(settings_.mode) + ")"; }

double Crushing::new_strength(double radius) {
  const double st = law_.draw(2 * radius, strength_rng_);
  return radius < settings_.comminution_radius ? kNever : st;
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

void Crushing::after_step(Simulation& sim, std::vector<events::Event>& out) {
  const World& w = sim.world();
  const Particles& p = w.particles;
  max_normal_force(w, fmax_);
  candidates_.clear();
  for (std::size_t q = 0; q < p.size(); ++q) {
    const double d2 = 4 * p.radius[q] * p.radius[q];
    if (fmax_[q] >= strength_[q] * d2) {  // never true for +inf
      const double sigma_ch = fmax_[q] / d2;
      candidates_.push_back({q, sigma_ch, fmax_[q], sigma_ch / strength_[q]});
    }
  }
  if (candidates_.empty()) return;
  std::sort(candidates_.begin(), candidates_.end(), [&](const Candidate& a, const Candidate& b) {
    if (a.ratio != b.ratio) return a.ratio > b.ratio;
    return p.id[a.slot] < p.id[b.slot];
  });
  break_grains(sim, candidates_, out);
}

void Crushing::break_grains(Simulation& sim, const std::vector<Candidate>& grains,
                            std::vector<events::Event>& out) {
  if (grains.empty()) return;
  World& w = sim.world();
  Particles& p = w.particles;
  const char* mode = crush_mode_name(settings_.mode);
  auto crush_event = [&](const Candidate& c) {
    events::Event e = grain_event(events::EventKind::crush, p, c.slot);
    e.value = c.sigma_ch;
    e.force = c.fmax;
    e.mode = mode;
    return e;
  };
  totals_.crushes += static_cast<std::int64_t>(grains.size());

  if (settings_.mode == CrushMode::soften) {
    for (const Candidate& c : grains) {
      out.push_back(crush_event(c));
      p.kn[c.slot] /= settings_.soften_factor;
      p.ks[c.slot] /= settings_.soften_factor;
      p.status[c.slot] = ParticleStatus::softened;
      strength_[c.slot] = kNever;
      events::Event e = grain_event(events::EventKind::stiffness_reduce, p, c.slot);
      e.value = settings_.soften_factor;
      out.push_back(e);
      for (Effect* fx : sim.effects()) fx->release_particle(w, c.slot, out);
    }
    sim.springs_changed();
    return;
  }

  // remove and fragments: the grains leave; fragments are appended after the compaction.
  std::vector<bool> keep(p.size(), true);
  std::vector<events::Event> head;        // per grain: crush, particle_remove
  std::vector<ParticleSpec> fragments;    // kFragments per grain, in grain order
  for (const Candidate& c : grains) {
    const std::size_t q = c.slot;
    if (!keep[q]) throw std::logic_error("crushing: a grain listed twice in one step");
    keep[q] = false;
    head.push_back(crush_event(c));
    head.push_back(grain_event(events::EventKind::particle_remove, p, q));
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
      fragments.push_back(s);
      kept_volume += sphere_volume(f.radius);
      kept_mass += density * sphere_volume(f.radius);
    }
    totals_.dust_mass += p.mass[q] - kept_mass;
    totals_.dust_volume += volume - kept_volume;
  }

  const std::vector<std::int64_t> remap = p.compact(keep);
  const std::size_t first_new = p.size();
  for (const ParticleSpec& s : fragments) p.add(s);
  totals_.fragments_inserted += static_cast<std::int64_t>(fragments.size());

  for (std::size_t g = 0; g < grains.size(); ++g) {
    out.push_back(head[2 * g]);
    out.push_back(head[2 * g + 1]);
    if (settings_.mode != CrushMode::fragments) continue;
    for (int k = 0; k < kFragments; ++k) {
      const std::size_t q = first_new + g * kFragments + static_cast<std::size_t>(k);
      events::Event e = grain_event(events::EventKind::fragment_insert, p, q);
      e.other = head[2 * g].particle;
      out.push_back(e);
    }
  }
  // Lists, contact histories (carried over for the survivors), every effect's per-particle
  // data (ours included: the fragments draw their strengths there) and the time step.
  sim.particles_changed(remap);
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

