// Resume continues only what it can continue exactly: a finished log, one another dem-sim is
// writing, a damaged or foreign checkpoint, one its macro row disagrees with, no checkpoint at
// all are refused with the reason, and the log is left as it was. A state with empty lists
// restores exactly; every cut of a state is refused.
#include "core/simulation.h"
#include "core/state_io.h"
#include "effects/bonds/parallel_bonds.h"
#include "effects/crushing/crushing.h"
#include "fault_fixtures.h"
#include "log_writer.h"
#include "run/runner.h"
#include "scene/scene.h"

namespace fs = std::filesystem;
using namespace dem;
using namespace dem::test;

TEST_CASE("resume refuses what it cannot continue, and leaves the log as it was", "[robust][resume][cli]") {
  const std::string done = scratch("done.db");
  Scene scene = load_scene(kScene);
  scene.loading->end_strain = 0.002;
  {
    PreparedRun run = prepare_run(scene);
    RunOptions opt;
    opt.out = done;
    REQUIRE(execute_run(run, opt).ok());
  }
  const std::string out = done + ".out";
  CHECK(dem_sim({"resume", done}, out) == 2);
  CHECK_THAT(slurp(out), Catch::Matchers::Contains("nothing to resume"));

  // Another dem-sim still writing it: neither resume nor run --force touches it.
  {
    auto writer = events::LogWriter::open_existing(done);
    CHECK_THROWS_WITH(resume_run(done, RunOptions{}), Catch::Matchers::Contains("being written by another dem-sim"));
    CHECK(dem_sim({"run", kScene, "--out", done, "--force"}, out) == 2);
    CHECK_THAT(slurp(out), Catch::Matchers::Contains("being written by another dem-sim"));
  }

  // A corrupt checkpoint is refused before anything is deleted.
  {
    sqlite3* h = nullptr;
    REQUIRE(sqlite3_open(done.c_str(), &h) == SQLITE_OK);
    REQUIRE(sqlite3_exec(h, "UPDATE run SET value = 'running' WHERE key = 'status';"
                            "UPDATE checkpoints SET state = substr(state, 1, length(state) - 9)"
                            " WHERE step = (SELECT max(step) FROM checkpoints);",
                         nullptr, nullptr, nullptr) == SQLITE_OK);
    sqlite3_close(h);
  }
  const auto before = rows(done, "events", "id");
  CHECK(dem_sim({"resume", done}, out) == 2);
  CHECK_THAT(slurp(out), Catch::Matchers::Contains("corrupt"));
  CHECK(rows(done, "events", "id") == before);

  // No checkpoints at all.
  const std::string none = scratch("none.db");
  scene.output.checkpoint_every_steps = 0;
  {
    PreparedRun run = prepare_run(scene);
    RunOptions opt;
    opt.out = none;
    REQUIRE(execute_run(run, opt).ok());
  }
  CHECK(query1(none, "SELECT count(*) FROM checkpoints") == "0");
  {
    sqlite3* h = nullptr;
    REQUIRE(sqlite3_open(none.c_str(), &h) == SQLITE_OK);
    REQUIRE(sqlite3_exec(h, "UPDATE run SET value = 'running' WHERE key = 'status'", nullptr, nullptr, nullptr) ==
            SQLITE_OK);
    sqlite3_close(h);
  }
  CHECK(dem_sim({"resume", none}, out) == 2);
  CHECK_THAT(slurp(out), Catch::Matchers::Contains("no checkpoint to resume from"));
  CHECK(dem_sim({"resume", std::string(DEM_TEST_SCRATCH) + "/absent.db"}, out) == 2);
  CHECK_THAT(slurp(out), Catch::Matchers::Contains("no such file"));
}

TEST_CASE("resume refuses a damaged checkpoint, one from another step, or one its macro row disagrees with",
          "[robust][resume][checkpoint]") {
  const std::string scene = tiny_scene(
      "ckpt.toml", "[loading]\nplaten_velocity_m_s = 0.1\nend_strain = 0.01\n[output]\ncheckpoint_every_steps = 200\n");
  const std::string db = scratch("ckpt.db"), out = db + ".out";
  REQUIRE(dem_sim({"run", scene, "--out", db, "--threads", "1"}, out) == 0);
  exec_sql(db, "UPDATE run SET value = 'running' WHERE key = 'status'");  // as if killed at the end
  const std::int64_t last = std::stoll(query1(db, "SELECT max(step) FROM checkpoints"));
  const std::string good = checkpoint_blob(db, last);
  const auto before = rows(db, "macro", "step");
  // A flipped byte anywhere past the header (the magic and format have messages of their own).
  for (std::size_t at = 40; at < good.size(); at += good.size() / 7) {
    INFO("byte " << at << " of " << good.size());
    std::string bad = good;
    bad[at] = static_cast<char>(bad[at] ^ 0x10);
    set_checkpoint_blob(db, last, bad);
    CHECK(dem_sim({"resume", db}, out) == 2);
    CHECK_THAT(slurp(out), Catch::Matchers::Contains("its checksum does not match its contents"));
  }
  // The step-0 checkpoint copied over the last: sound, but of another step.
  set_checkpoint_blob(db, last, checkpoint_blob(db, 0));
  CHECK(dem_sim({"resume", db}, out) == 2);
  CHECK_THAT(slurp(out), Catch::Matchers::Contains("the checkpoint at step " + std::to_string(last) +
                                                   " holds the state of step 0"));
  CHECK(rows(db, "macro", "step") == before);  // refused before anything was deleted
  // Its own blob, but the macro row logged with it says otherwise.
  set_checkpoint_blob(db, last, good);
  exec_sql(db, "UPDATE macro SET particles = particles + 1 WHERE step = " + std::to_string(last));
  CHECK(dem_sim({"resume", db}, out) == 2);
  CHECK_THAT(slurp(out), Catch::Matchers::Contains("disagrees with the macro row of its step"));
  exec_sql(db, "UPDATE macro SET particles = particles - 1 WHERE step = " + std::to_string(last));
  // A scene in the log that gives other solver settings than the checkpoint was saved with:
  // refused, naming the setting and both values.
  const std::string settings_refused = "saved with other solver settings than run.scene gives: ";
  exec_sql(db, "UPDATE run SET value = replace(value, 'local = 0.7', 'local = 0.6') WHERE key = 'scene'");
  CHECK(dem_sim({"resume", db}, out) == 2);
  CHECK_THAT(slurp(out), Catch::Matchers::Contains(settings_refused + "damping.local = 0.7 against 0.6"));
  const std::string mass_scaling = "'[timestep]' || char(10) || 'mass_scaling = true' || char(10)";
  exec_sql(db, "UPDATE run SET value = replace(value, 'local = 0.6', 'local = 0.7') || " + mass_scaling +
                   " WHERE key = 'scene'");
  CHECK(dem_sim({"resume", db}, out) == 2);
  CHECK_THAT(slurp(out), Catch::Matchers::Contains(settings_refused + "timestep.mass_scaling = false against true"));
  exec_sql(db, "UPDATE run SET value = replace(value, " + mass_scaling + ", '') WHERE key = 'scene'");
  CHECK(rows(db, "macro", "step") == before);
  // Undamaged, it resumes (and, at the end already, completes at once).
  CHECK(rows(db, "macro", "step") == before);
  CHECK(dem_sim({"resume", db}, out) == 0);
  CHECK(query1(db, "SELECT value FROM run WHERE key = 'status'") == "completed");
}

TEST_CASE("every solver setting that differs is named by its scene key, with both values", "[resume][checkpoint]") {
  const SolverSettings saved;
  std::vector<std::string> keys;
  visit_settings([&keys](const char* key, const auto&) { keys.push_back(key); }, saved);
  REQUIRE(!keys.empty());
  CHECK(differing_setting(saved, saved).empty());
  for (std::size_t changed = 0; changed < keys.size(); ++changed) {
    SolverSettings wanted = saved;
    std::size_t at = 0;
    visit_settings(
        [&](const char*, auto& field) {
          using T = std::remove_reference_t<decltype(field)>;
          if (at++ != changed) return;
          if constexpr (std::is_same_v<T, bool>) field = !field;
          else if constexpr (std::is_same_v<T, double>) field = field * 2 + 1;
          else field = field.value_or(1e-7) * 2;
        },
        wanted);
    INFO(keys[changed]);
    CHECK(differing_setting(saved, wanted).rfind(keys[changed] + " = ", 0) == 0);
  }
  SolverSettings wanted = saved;
  wanted.dt_fixed = 2e-8;
  CHECK(differing_setting(saved, wanted) == "timestep.fixed_s = none against 2e-08");
}

namespace {

// A small simulation with both stateful effects, from a world of a few grains.
std::unique_ptr<Simulation> small_sim(World w, const SolverSettings& s) {
  auto sim = std::make_unique<Simulation>(std::move(w), s);
  BondSettings b;
  b.radius_ratio = 0.5;
  b.normal_stiffness = b.shear_stiffness = 1e12;
  b.tensile_strength = b.shear_strength = 1e7;
  sim->add_effect(std::make_unique<ParallelBonds>(b));
  CrushingSettings c;
  c.mode = CrushMode::fragments;
  c.strength = 4e7;
  c.weibull_modulus = 3.0;
  c.weibull_reference_diameter = 2e-3;
  c.comminution_radius = 0.25e-3;
  sim->add_effect(std::make_unique<Crushing>(c, 3, sim->world()));
  return sim;
}

std::unique_ptr<Simulation> restored(const std::string& state) {
  auto [settings, world] = Simulation::read_state_world(state);
  auto sim = small_sim(std::move(world), settings);
  sim->load_state(state);
  return sim;
}

}  // namespace

// The fuzzer's first find (scripts/fuzz, fuzz_checkpoint): a state with empty lists passed a
// null pointer to memcpy. Here: empty lists restore, and no cut or damage of a state is taken.
TEST_CASE("a state with empty lists restores exactly and every truncation of a state is refused", "[robust][checkpoint]") {
  World w;
  for (int k = 0; k < 3; ++k) {  // apart: no contacts, no bonds
    ParticleSpec p;
    p.position = Vec3(0.01 * k, 0, 0);
    p.radius = 1e-3;
    p.density = 2650;
    p.kn = p.ks = 4e6;
    p.friction = 0.5;
    w.particles.add(p);
  }
  SolverSettings s;
  s.skin = 1e-4;
  auto sim = small_sim(w, s);
  sim->initialise();
  for (int k = 0; k < 5; ++k) sim->step();
  REQUIRE(sim->world().contacts.size() == 0);
  const std::string state = sim->save_state();
  auto copy = restored(state);
  CHECK(copy->save_state() == state);
  for (int k = 0; k < 5; ++k) sim->step(), copy->step();
  CHECK(copy->save_state() == sim->save_state());

  for (std::size_t n = 0; n < state.size(); ++n) {
    INFO("cut at " << n << " of " << state.size());
    CHECK_THROWS_AS(restored(state.substr(0, n)), CheckpointError);
  }
  CHECK_THROWS_AS(restored(state + "x"), CheckpointError);
  std::string other = state;
  other[3] = 'X';  // the magic
  CHECK_THROWS_WITH(restored(other), Catch::Matchers::Contains("not a dem-sim checkpoint"));
}
