// From a scene to a simulation ready to step: the sample (read, rained or grown), the world,
// the solver settings, the scene's effects, and the checks that need the sample (overlaps, the
// effects' own, a run that could never end).
#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "core/effect_settings.h"
#include "core/number_text.h"
#include "run/run_parts.h"
#include "sample/packing.h"
#include "walls/walls.h"

namespace dem {

namespace {

// More steps than this is no run that ends (10 days at a million steps a second); far beyond
// it, time + dt == time and the run would never end at all.
constexpr double kMaxSteps = 1e12;

// Settings that only conflict once the sample is known: each effect's, refused with the key and
// the numbers.
void check_against_sample(const Scene& scene, const Packing& pk) {
  SampleFacts facts;
  facts.height = pk.height;
  for (double r : pk.radius) facts.radius_max = std::max(facts.radius_max, r);
  for (const auto& fx : scene.effects) fx->check_sample(facts, scene.path);
}

// An input packing whose grains overlap by more than this fraction of the smaller radius is
// refused: relaxing it would release a spring energy of order k (overlap)^2 per pair in a few
// steps, which either explodes or rearranges the sample into something else than was given.
// (A packing loaded to a few MPa has overlaps of a few % of a radius.)
constexpr double kMaxInputOverlap = 0.25;

void refuse_large_overlaps(const World& w, const Scene& scene) {
  const Particles& p = w.particles;
  const ContactList& c = w.contacts;
  for (std::size_t k = 0; k < c.size(); ++k) {
    const std::uint32_t a = c.i[k], b = c.j[k];
    const double overlap = p.radius[a] + p.radius[b] - (p.x[b] - p.x[a]).norm();
    const double r = std::min(p.radius[a], p.radius[b]);
    if (overlap > kMaxInputOverlap * r) {
      std::ostringstream m;
      m << scene.path << ": sample: grains " << p.id[a] << " and " << p.id[b] << " overlap by " << overlap
        << " m, " << overlap / r << " of the smaller radius (at most " << kMaxInputOverlap
        << " is accepted); relax the packing before loading it";
      throw SceneError(m.str());
    }
  }
}

}  // namespace

std::string effects_not_split(const Simulation& sim) {
  std::string names;
  for (const Effect* e : sim.effects())
    if (e->name() != "bonds" && e->name().rfind("crushing(", 0) != 0) names += (names.empty() ? "" : ", ") + e->name();
  if (!names.empty())
    return "a run across MPI ranks takes only contacts, damping, walls, the platen, bonds and crushing so far "
           "(docs/MPI-PLAN.md); it has " + names;
  // Split across ranks, a crush changes the particle set through Domain::change_particles and a build.
  for (const Effect* e : sim.effects())
    if (sim.settings().local_updates && (e->name() == "crushing(remove)" || e->name() == "crushing(fragments)"))
      return "neighbour.local_updates = true, and a run across MPI ranks builds the Verlet list anew after every "
             "crush (with false, one process gives the same log as the ranks)";
  return {};
}

double end_time(const Scene& sc, const BoxGeometry& box) {
  return sc.loading ? sc.loading->end_strain * box.h0 / sc.loading->platen_velocity : sc.duration.value_or(0);
}

SolverSettings solver_settings(const Scene& scene, double sample_skin) {
  SolverSettings s;
  s.skin = scene.skin.value_or(sample_skin);
  s.local_damping = scene.local_damping.value_or(0.0);
  s.dt_safety = scene.timestep.safety_factor;
  s.dt_fixed = scene.timestep.fixed;
  s.mass_scaling = scene.timestep.mass_scaling;
  s.spatial_sort = scene.spatial_sort;
  s.local_updates = scene.local_updates;
  return s;
}

// The scene's effects, in the registry's order (effects/registry.h): a checkpoint stores their
// states in this order. Built before initialise(), so that the first time step counts their
// springs (the bonds'); on a resume they are built empty of what they would install, and the
// checkpoint's state fills them. A fresh run's table records what building the effects found.
void add_scene_effects(PreparedRun& run, const Scene& scene, EffectStart start) {
  for (const auto& settings : scene.effects) {
    std::unique_ptr<Effect> fx;
    try {
      fx = settings->build(run.sim->world(), scene.seed, start);
    } catch (const EffectNotBuilt& e) {
      throw EffectNotBuilt(scene.path + ": " + e.what());
    } catch (const SceneError& e) {  // e.g. more target_bonds than the sample has pairs
      throw SceneError(scene.path + ": " + e.what());
    }
    if (start == EffectStart::fresh) fx->start_facts(run.facts);
    run.sim->add_effect(std::move(fx));
  }
}

PreparedRun prepare_run(const Scene& scene, std::unique_ptr<Domain> domain) {
  PreparedRun run;
  run.scene = scene;
  MadeSample made = make_scene_sample(scene);
  const Packing& pk = made.packing;
  run.sample_origin = std::move(made.origin);
  run.box = {scene.sample.box_x, scene.sample.box_y, pk.height};

  World w;
  const double v_platen = scene.loading ? scene.loading->platen_velocity : 0.0;
  w.walls = BoxWalls::make(run.box.lx, run.box.ly, pk.height, scene.wall_materials(), v_platen,
                           scene.loading && scene.loading->both_platens);
  double r_min = pk.radius[0];
  w.particles.reserve(pk.centre.size());
  for (std::size_t q = 0; q < pk.centre.size(); ++q) {
    ParticleSpec spec;
    spec.position = pk.centre[q];
    if (!pk.velocity.empty()) spec.velocity = pk.velocity[q], spec.spin = pk.spin[q];
    spec.radius = pk.radius[q];
    spec.material = pk.material.empty() ? 0 : pk.material[q];
    const MaterialSettings* m = scene.find_material(spec.material);  // the packing file's reader checked it
    if (!m) throw std::logic_error("sample: grain " + std::to_string(q) + " of an unknown material");
    spec.density = m->density;
    spec.kn = m->kn;
    spec.ks = m->ks;
    spec.friction = m->friction;
    w.particles.add(spec);
    r_min = std::min(r_min, pk.radius[q]);
  }
  check_against_sample(scene, pk);
  run.sim = std::make_unique<Simulation>(std::move(w), solver_settings(scene, 0.05 * r_min));
  add_scene_effects(run, scene, EffectStart::fresh);
  if (domain) {
    // Stages 2-4 of docs/MPI-PLAN.md: contacts, damping, walls, the platen, bonds and crushing;
    // the other effects follow.
    if (const std::string why = effects_not_split(*run.sim); !why.empty())
      throw SceneError(scene.path + ": " + why + ": run it in one process");
    if (!scene.spatial_sort)
      throw SceneError(scene.path + ": a run across MPI ranks orders its grains by the spatial sort; "
                       "neighbour.spatial_sort = false cannot be split");
    run.sim->set_domain(std::move(domain));
  }
  run.sim->initialise();

  refuse_large_overlaps(run.sim->world(), scene);
  const TimeStepEstimate& est = run.sim->time_step_estimate();
  if (scene.timestep.fixed && *scene.timestep.fixed > est.critical)
    throw SceneError(scene.path + ": timestep.fixed_s = " + exact_text(*scene.timestep.fixed) +
                     " s exceeds the stability estimate " + exact_text(est.critical) +
                     " s; lower it, or use safety_factor to scale the estimate");
  const double t_end = end_time(scene, run.box), dt = run.sim->world().dt;
  if (!(t_end / dt <= kMaxSteps)) {  // also a step of 0 (a mass or stiffness at a double's limits)
    std::ostringstream m;
    m << scene.path << ": the run would take about " << t_end / dt << " steps, more than the " << kMaxSteps
      << " any run can take: to t = " << t_end << " s ("
      << (scene.loading ? "loading.end_strain x H0 / loading.platen_velocity_m_s" : "run.duration_s") << ") at dt = "
      << dt << " s ("
      << (scene.timestep.fixed ? std::string("timestep.fixed_s")
                               : "the " + est.explain() + (scene.materials.empty()
                                                                ? ", from material.density_kg_m3, kn_N_m and ks_N_m"
                                                                : ", from the materials' density_kg_m3, kn_N_m and ks_N_m"))
      << ")";
    throw SceneError(m.str());
  }
  return run;
}

}  // namespace dem
