// dem-sim export: the state at a step, rebuilt from the log, written as a packing (read back it is
// the replayed state, and a scene loads and runs it), a LAMMPS dump (header, atom count, rows
// parsed back) and a VTK PolyData file (well-formed XML, one point per live grain); usage errors
// exit 2 with a message naming the option and leave nothing behind.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "log_reader.h"
#include "replay_state.h"
#include "run/runner.h"
#include "sample/packing.h"
#include "scene/scene.h"
#include "scene_text.h"

using namespace dem;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  fs::create_directories(DEM_TEST_SCRATCH);
  return fs::path(DEM_TEST_SCRATCH) / name;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

struct Exported {
  int status = -1;
  std::string out, err;
};

// Each call's output in files of its own: ctest runs this binary's test cases as separate
// processes at once (-j2), all in one scratch folder.
Exported run_export(const std::string& args) {
  static int calls = 0;
  const std::string tag = std::to_string(getpid()) + "-" + std::to_string(calls++);
  const fs::path o = scratch("export-" + tag + ".stdout"), e = scratch("export-" + tag + ".stderr");
  const std::string cmd = std::string(DEM_SIM_EXE) + " export " + args + " >" + o.string() + " 2>" + e.string();
  const int rc = std::system(cmd.c_str());
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, slurp(o), slurp(e)};
}

fs::path run_scene(const std::string& name, const std::string& text) {
  const fs::path db = scratch(name + ".db");
  fs::remove(db);
  PreparedRun run = prepare_run(parse_scene(text, scratch(name + ".toml").string()));
  RunOptions opt;
  opt.out = db.string();
  opt.threads = 1;
  REQUIRE(execute_run(run, opt).ok());
  return db;
}

std::vector<std::string> words(const std::string& line) {
  std::istringstream s(line);
  std::vector<std::string> w;
  for (std::string x; s >> x;) w.push_back(x);
  return w;
}

// A LAMMPS dump file of one frame, read as LAMMPS's read_dump and OVITO read it: the ITEM
// header lines in order, then one row of numbers per atom under the ATOMS columns.
struct Dump {
  long long timestep = -1;
  long long atoms = -1;
  std::string bounds;                          // "pp pp pp", "ff ff ff", ...
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  std::vector<std::string> columns;
  std::vector<std::map<std::string, double>> rows;
};

Dump read_dump(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  Dump d;
  auto next = [&](const std::string& expect) {
    REQUIRE(std::getline(in, line));
    REQUIRE(line.rfind(expect, 0) == 0);
    return line.substr(expect.size());
  };
  next("ITEM: TIMESTEP");
  REQUIRE(std::getline(in, line));
  d.timestep = std::stoll(line);
  next("ITEM: NUMBER OF ATOMS");
  REQUIRE(std::getline(in, line));
  d.atoms = std::stoll(line);
  d.bounds = next("ITEM: BOX BOUNDS ");
  for (int k = 0; k < 3; ++k) {
    REQUIRE(std::getline(in, line));
    const auto w = words(line);
    REQUIRE(w.size() == 2);
    d.lo[k] = std::stod(w[0]), d.hi[k] = std::stod(w[1]);
  }
  d.columns = words(next("ITEM: ATOMS "));
  while (std::getline(in, line)) {
    const auto w = words(line);
    REQUIRE(w.size() == d.columns.size());
    std::map<std::string, double> row;
    for (std::size_t k = 0; k < w.size(); ++k) {
      std::size_t used = 0;
      row[d.columns[k]] = std::stod(w[k], &used);
      REQUIRE(used == w[k].size());
    }
    d.rows.push_back(row);
  }
  return d;
}

// Well-formed XML, checked as a parser would: tags nest and close, attribute values are quoted,
// comments hold no "--", one root element, no stray markup in text. Returns the elements'
// attributes in document order (name, attributes) and each element's text.
struct XmlElement {
  std::string name;
  std::map<std::string, std::string> attributes;
  std::string text;
};
std::vector<XmlElement> parse_xml(const std::string& doc) {
  std::vector<XmlElement> all;
  std::vector<std::size_t> open;
  int roots = 0;
  std::size_t i = 0;
  while (i < doc.size()) {
    if (doc[i] != '<') {
      const std::size_t end = doc.find('<', i);
      const std::string text = doc.substr(i, end == std::string::npos ? std::string::npos : end - i);
      REQUIRE(text.find('>') == std::string::npos);
      REQUIRE(text.find('&') == std::string::npos);
      if (!open.empty()) all[open.back()].text += text;
      else REQUIRE(text.find_first_not_of(" \t\r\n") == std::string::npos);
      if (end == std::string::npos) break;
      i = end;
      continue;
    }
    if (doc.compare(i, 4, "<!--") == 0) {
      const std::size_t end = doc.find("-->", i + 4);
      REQUIRE(end != std::string::npos);
      REQUIRE(doc.substr(i + 4, end - i - 4).find("--") == std::string::npos);
      i = end + 3;
      continue;
    }
    if (doc.compare(i, 2, "<?") == 0) {
      REQUIRE(i == 0);  // the declaration, first
      const std::size_t end = doc.find("?>", i);
      REQUIRE(end != std::string::npos);
      i = end + 2;
      continue;
    }
    const std::size_t end = doc.find('>', i);
    REQUIRE(end != std::string::npos);
    std::string tag = doc.substr(i + 1, end - i - 1);
    i = end + 1;
    if (tag[0] == '/') {
      REQUIRE(!open.empty());
      REQUIRE(all[open.back()].name == tag.substr(1));
      open.pop_back();
      continue;
    }
    const bool self_closing = tag.back() == '/';
    if (self_closing) tag.pop_back();
    XmlElement el;
    std::size_t k = tag.find_first_of(" \t\n");
    el.name = tag.substr(0, k);
    REQUIRE(!el.name.empty());
    while (k != std::string::npos && k < tag.size()) {
      k = tag.find_first_not_of(" \t\n", k);
      if (k == std::string::npos) break;
      const std::size_t eq = tag.find('=', k);
      REQUIRE(eq != std::string::npos);
      REQUIRE(tag[eq + 1] == '"');
      const std::size_t close = tag.find('"', eq + 2);
      REQUIRE(close != std::string::npos);
      REQUIRE(el.attributes.emplace(tag.substr(k, eq - k), tag.substr(eq + 2, close - eq - 2)).second);
      k = close + 1;
    }
    if (open.empty()) ++roots;
    all.push_back(el);
    if (!self_closing) open.push_back(all.size() - 1);
  }
  REQUIRE(open.empty());
  REQUIRE(roots == 1);
  return all;
}

std::size_t count_numbers(const std::string& text) {
  std::istringstream s(text);
  std::size_t n = 0;
  for (double v; s >> v;) ++n;
  REQUIRE(s.eof());
  return n;
}

std::vector<double> numbers(const std::string& text) {
  std::istringstream s(text);
  std::vector<double> v;
  for (double x; s >> x;) v.push_back(x);
  REQUIRE(s.eof());
  return v;
}

// A VTP's point arrays by name ("points": the coordinates), each its numbers in point order.
std::map<std::string, std::vector<double>> vtp_arrays(const fs::path& file) {
  const auto xml = parse_xml(slurp(file));
  REQUIRE(xml.front().name == "VTKFile");
  std::map<std::string, std::vector<double>> arrays;
  std::string within;
  for (const auto& el : xml) {
    if (el.name == "PointData" || el.name == "Points" || el.name == "Verts" || el.name == "Lines") within = el.name;
    if (el.name != "DataArray") continue;
    if (within == "Points") arrays["points"] = numbers(el.text);
    else if (within == "PointData") arrays[el.attributes.at("Name")] = numbers(el.text);
  }
  return arrays;
}

bool close_rel(double a, double b, double rel) { return std::abs(a - b) <= rel * std::max(std::abs(a), std::abs(b)); }

}  // namespace

TEST_CASE("a crushing run exported at any step gives the replayed state as a packing, a LAMMPS dump and a VTP",
          "[export]") {
  static const fs::path db = run_scene("crushing", dem::test::bonded_crushing_scene("fragments"));  // once for every section
  events::LogReader log(db.string());
  const auto snaps = log.snapshots();
  REQUIRE(snaps.size() == 2);  // start and end only
  const std::int64_t last = snaps.back().step;
  std::size_t fragments = 0;
  for (const auto& e : log.events()) fragments += e.kind == events::EventKind::fragment_insert;
  REQUIRE(fragments > 0);  // the state to export has grains that were not in the sample

  const replay::ReplayState want = replay::state_at(log, last);
  const fs::path packing = scratch("last.txt");
  fs::remove(packing);
  Exported r = run_export(db.string() + " --step last --format packing --out " + packing.string());
  REQUIRE(r.status == 0);
  CHECK(r.err.empty());
  CHECK_THAT(r.out, Catch::Matchers::Contains("step: " + std::to_string(last) + " (strain "));
  CHECK_THAT(r.out, Catch::Matchers::Contains("positions: of the snapshot at step " + std::to_string(last)));
  CHECK_THAT(r.out, Catch::Matchers::Contains(std::to_string(want.particles.size()) + " particles"));

  SECTION("the packing, read back, is the replayed state: ids in order, positions, radii, the platen") {
    const Packing pk = read_packing_file(packing.string(), 0.015, 0.015);
    REQUIRE(pk.centre.size() == want.particles.size());
    CHECK(pk.height == snaps.back().height);
    std::size_t q = 0;
    for (const auto& [id, p] : want.particles) {
      INFO("particle " << id);
      CHECK(close_rel(pk.centre[q][0], p.x, 1e-12));
      CHECK(close_rel(pk.centre[q][1], p.y, 1e-12));
      CHECK(close_rel(pk.centre[q][2], p.z, 1e-12));
      CHECK(pk.radius[q] == p.radius);
      ++q;
    }
    // Each row names its particle id, in id order.
    std::vector<std::int64_t> ids;
    std::istringstream in(slurp(packing));
    for (std::string line; std::getline(in, line);)
      if (const auto at = line.find("# id "); at != std::string::npos) ids.push_back(std::stoll(line.substr(at + 5)));
    std::vector<std::int64_t> want_ids;
    for (const auto& [id, p] : want.particles) want_ids.push_back(id);
    CHECK(ids == want_ids);
  }

  SECTION("a scene loads the packing as its sample and runs from it") {
    const fs::path scene = scratch("restart.toml");
    {
      std::ofstream(scene) << "seed = 1\n[sample]\ngenerator = \"file\"\nfile = \"last.txt\"\nbox_x_m = 0.015\nbox_y_m = 0.015\n"
                           << dem::test::kPaperMaterialAndWalls
                           << "[damping]\nlocal = 0.7\n[loading]\nplaten_velocity_m_s = 0.5\nend_strain = 0.001\n"
                              "[output]\nmacro_every_steps = 100\n";
    }
    const fs::path restart = run_scene("restart", slurp(scene));
    events::LogReader again(restart.string());
    const auto grains = again.snapshot_particles(0);
    REQUIRE(grains.size() == want.particles.size());
    auto p = want.particles.begin();
    for (const auto& g : grains) {  // the new run's ids are 0..n-1 in the file's order
      CHECK(g.radius == p->second.radius);
      ++p;
    }
    CHECK(again.run_value("status") == std::optional<std::string>("completed"));
  }

  SECTION("the LAMMPS dump has the header, one row per live grain, and the replayed values") {
    const fs::path dump = scratch("last.dump");
    fs::remove(dump);
    r = run_export(db.string() + " --format lammps-dump --out " + dump.string());  // --step defaults to last
    REQUIRE(r.status == 0);
    const Dump d = read_dump(dump);
    CHECK(d.timestep == last);
    CHECK(d.atoms == static_cast<long long>(want.particles.size()));
    CHECK(d.rows.size() == want.particles.size());
    CHECK(d.bounds == "ff ff ff");
    CHECK(d.lo[0] == 0);
    CHECK(d.hi[0] == 0.015);
    CHECK(d.hi[1] == 0.015);
    CHECK(d.hi[2] == snaps.back().height);
    CHECK(d.columns == std::vector<std::string>{"id", "type", "x", "y", "z", "radius", "status", "log_id"});
    std::size_t q = 0;
    for (const auto& [id, p] : want.particles) {
      const auto& row = d.rows[q++];
      CHECK(row.at("id") == static_cast<double>(id + 1));  // LAMMPS ids start at 1
      CHECK(row.at("log_id") == static_cast<double>(id));
      CHECK(row.at("type") == 1);
      CHECK(close_rel(row.at("x"), p.x, 1e-12));
      CHECK(close_rel(row.at("z"), p.z, 1e-12));
      CHECK(row.at("radius") == p.radius);
      CHECK(row.at("status") == static_cast<double>(static_cast<int>(p.status)));
    }
  }

  SECTION("the VTP is well-formed XML with one point per live grain and radius, id and status arrays") {
    const fs::path vtp = scratch("last.vtp");
    fs::remove(vtp);
    r = run_export(db.string() + " --step " + std::to_string(last) + " --format vtp --out " + vtp.string());
    REQUIRE(r.status == 0);
    const auto xml = parse_xml(slurp(vtp));
    REQUIRE(xml.front().name == "VTKFile");
    CHECK(xml.front().attributes.at("type") == "PolyData");
    std::size_t pieces = 0, n = want.particles.size();
    std::map<std::string, std::size_t> arrays;
    for (const auto& el : xml) {
      if (el.name == "Piece") {
        ++pieces;
        CHECK(el.attributes.at("NumberOfPoints") == std::to_string(n));
      }
      if (el.name == "DataArray" && el.attributes.count("Name")) arrays[el.attributes.at("Name")] = count_numbers(el.text);
      if (el.name == "DataArray" && el.attributes.count("NumberOfComponents"))
        CHECK(count_numbers(el.text) == 3 * n);  // the points
    }
    CHECK(pieces == 1);
    CHECK(arrays.at("radius") == n);
    CHECK(arrays.at("id") == n);
    CHECK(arrays.at("status") == n);
    CHECK(arrays.at("material") == n);
    CHECK(arrays.at("velocity") == 3 * n);  // the last step has a checkpoint
    CHECK_THAT(r.out, Catch::Matchers::Contains("velocities: of the checkpoint at step " + std::to_string(last)));

    // The values, point by point in id order: positions to the file's 9 significant digits
    // (relative 5e-9, below 1e-10 m here), radii, ids and status as the replayed state's.
    const auto a = vtp_arrays(vtp);
    std::size_t q = 0;
    for (const auto& [id, p] : want.particles) {
      INFO("particle " << id);
      CHECK(a.at("id")[q] == static_cast<double>(id));
      CHECK(close_rel(a.at("points")[3 * q], p.x, 1e-8));
      CHECK(close_rel(a.at("points")[3 * q + 1], p.y, 1e-8));
      CHECK(close_rel(a.at("points")[3 * q + 2], p.z, 1e-8));
      CHECK(close_rel(a.at("radius")[q], p.radius, 1e-8));
      CHECK(a.at("status")[q] == static_cast<double>(static_cast<int>(p.status)));
      CHECK(a.at("material")[q] == 0);
      ++q;
    }
  }

  SECTION("a step between snapshots: the state after its events, the positions of the snapshot before, said so") {
    // The first fragment's step: the state there has its fragments, the others stand at step 0.
    std::int64_t at = 0;
    for (const auto& e : log.events())
      if (e.kind == events::EventKind::fragment_insert) {
        at = e.step;
        break;
      }
    const replay::ReplayState mid = replay::state_at(log, at + 1);
    const fs::path dump = scratch("mid.dump");
    fs::remove(dump);
    r = run_export(db.string() + " --step " + std::to_string(at + 1) + " --format lammps-dump --out " + dump.string());
    REQUIRE(r.status == 0);
    const Dump d = read_dump(dump);
    CHECK(d.atoms == static_cast<long long>(mid.particles.size()));
    std::int64_t state_step = 0;  // the last event at or before at + 1
    for (const auto& e : log.events(at + 1)) state_step = e.step;
    CHECK(d.timestep == state_step);
    CHECK_THAT(r.out, Catch::Matchers::Contains("the last snapshot or event at or before step " + std::to_string(at + 1)));
    CHECK_THAT(r.out, Catch::Matchers::Contains("positions: of the snapshot at step 0"));
    CHECK_THAT(r.err, Catch::Matchers::Contains("note: the grains stand where they were at step 0"));

    // A VTP there has no velocities (the log has none for that step), and says why.
    const fs::path vtp = scratch("mid.vtp");
    fs::remove(vtp);
    r = run_export(db.string() + " --step " + std::to_string(at + 1) + " --format vtp --out " + vtp.string());
    REQUIRE(r.status == 0);
    CHECK_THAT(r.out, Catch::Matchers::Contains("velocities: none in the file (the positions are of an earlier step"));
    const auto a = vtp_arrays(vtp);
    CHECK(a.at("radius").size() == mid.particles.size());
    CHECK(a.count("velocity") == 0);
  }

  SECTION("--strain picks the recorded step that shows it") {
    const fs::path dump = scratch("strain.dump");
    fs::remove(dump);
    std::ostringstream strain;
    strain.precision(17);
    strain << snaps.back().strain;
    r = run_export(db.string() + " --strain " + strain.str() + " --format lammps-dump --out " + dump.string());
    REQUIRE(r.status == 0);
    CHECK(read_dump(dump).timestep == last);
    r = run_export(db.string() + " --strain 0 --format lammps-dump --out " + dump.string() + " --force");
    REQUIRE(r.status == 0);
    CHECK(read_dump(dump).atoms == static_cast<long long>(log.snapshot_particles(0).size()));
  }
}

TEST_CASE("dem-sim export refuses a missing log, a step beyond the run and an unknown format, writing nothing",
          "[export][bad-input]") {
  const fs::path db = run_scene("small", dem::test::grown_sample(3, 60, 0.012, 0.42) + dem::test::kPaperMaterialAndWalls +
                                             "[loading]\nplaten_velocity_m_s = 0.5\nend_strain = 0.0005\n");
  events::LogReader log(db.string());
  const std::int64_t last = log.snapshots().back().step;
  // In a folder of its own, where no other test case's export leaves a .partial. file.
  const fs::path out = scratch("refused/refused.txt");
  fs::create_directories(out.parent_path());
  fs::remove(out);
  auto leftovers = [&] {
    std::size_t n = 0;
    for (const auto& f : fs::directory_iterator(out.parent_path()))
      n += f.path().filename().string().find(".partial.") != std::string::npos;
    return n;
  };
  struct Case {
    std::string args, message;
  };
  const std::string to = " --out " + out.string();
  const std::vector<Case> cases = {
      {scratch("missing.db").string() + " --format packing" + to, "dem-sim: " + scratch("missing.db").string() + ": no such file"},
      {db.string() + " --step " + std::to_string(last + 1) + " --format packing" + to,
       "dem-sim: --step " + std::to_string(last + 1) + " is beyond the run: its log ends at step " + std::to_string(last)},
      {db.string() + " --strain 0.5 --format vtp" + to, "dem-sim: --strain 0.5 is beyond the run"},
      {db.string() + " --step twelve --format vtp" + to, "dem-sim: --step: expected a step number (0 or more) or 'last', got twelve"},
      {db.string() + " --step -3 --format vtp" + to, "dem-sim: --step: expected a step number"},
      {db.string() + " --format xyz" + to, "dem-sim: --format: xyz not in {packing,lammps-dump,vtp}"},
      {db.string() + " --format vtp", "dem-sim: --out is required"},
      {db.string() + " --out " + out.string(), "dem-sim: --format is required"},
      {db.string() + " --step 1 --strain 0.0001 --format vtp" + to, "dem-sim: --step excludes --strain"},
      {db.string() + " --format vtp --out " + scratch("no-such-folder/x.vtp").string(), "dem-sim: --out "},
      {db.string() + " --format packing --out " + db.string() + " --force", "is the log itself"},
  };
  for (const Case& c : cases) {
    INFO(c.args);
    const Exported r = run_export(c.args);
    CHECK(r.status == 2);
    CHECK_THAT(r.err, Catch::Matchers::Contains(c.message));
    CHECK_FALSE(fs::exists(out));
    CHECK(leftovers() == 0);
  }
  CHECK(events::LogReader(db.string()).run_value("status") == std::optional<std::string>("completed"));

  // An existing file is kept unless --force.
  { std::ofstream(out) << "mine\n"; }
  Exported r = run_export(db.string() + " --format packing" + to);
  CHECK(r.status == 2);
  CHECK_THAT(r.err, Catch::Matchers::Contains("already exists; pass --force"));
  CHECK(slurp(out) == "mine\n");
  r = run_export(db.string() + " --format packing --force" + to);
  CHECK(r.status == 0);
  CHECK(read_packing_file(out.string(), 0.012, 0.012).centre.size() == log.snapshot_particles(last).size());
  CHECK(leftovers() == 0);
}

TEST_CASE("a run of two materials exports each grain's material, a fragment its parent's, and a scene loads it back",
          "[export][materials]") {
  // 120 grains, every third of material 1 (the same properties as 0, so that grains crush as in
  // one material), left at their growth pressure so that some crush into fragments.
  Packing grown = grow_packing(parse_scene(dem::test::grown_sample(5, 120, 0.012, 0.40) + "seating_stress_Pa = 1e9\n" +
                                               dem::test::kPaperMaterialAndWalls + "[run]\nduration_s = 1e-3\n",
                                           "grow.toml"));
  for (std::size_t q = 0; q < grown.centre.size(); ++q) grown.material.push_back(q % 3 == 0 ? 1 : 0);
  const fs::path start = scratch("two-materials.txt");
  write_packing_file(start.string(), grown);
  const fs::path db = run_scene("two-materials", "[sample]\ngenerator = \"file\"\nfile = \"" + start.string() +
                                                     "\"\nbox_x_m = 0.012\nbox_y_m = 0.012\n" +
                                                     dem::test::kPaperMaterialAndWalls + dem::test::kTwinMaterial +
                                                     dem::test::kFastFragmentsLoading);
  // Each particle's material from the log's events: the start's grains are ids 0..119 in the
  // file's order, a fragment is of its parent's.
  events::LogReader log(db.string());
  std::map<std::int64_t, int> material;
  for (std::size_t q = 0; q < grown.material.size(); ++q) material[static_cast<std::int64_t>(q)] = grown.material[q];
  std::size_t fragments_of_1 = 0;
  for (const auto& e : log.events())
    if (e.kind == events::EventKind::fragment_insert) {
      material[e.particle] = material.at(e.other);
      fragments_of_1 += material[e.particle] == 1;
    }
  REQUIRE(fragments_of_1 > 0);
  const replay::ReplayState want = replay::state_at(log, log.snapshots().back().step);

  const fs::path packing = scratch("two-materials-last.txt"), dump = scratch("two-materials-last.dump");
  fs::remove(packing), fs::remove(dump);
  REQUIRE(run_export(db.string() + " --format packing --out " + packing.string()).status == 0);
  REQUIRE(run_export(db.string() + " --format lammps-dump --out " + dump.string()).status == 0);
  // The packing's last column, read back (only the scene's ids 0 and 1 are taken).
  const Packing pk = read_packing_file(packing.string(), 0.012, 0.012, PackingMaterials{{0, 2650.0}, {1, 2650.0}});
  REQUIRE(pk.material.size() == want.particles.size());
  std::size_t q = 0;
  for (const auto& [id, p] : want.particles) {
    INFO("particle " << id);
    CHECK(pk.material[q++] == material.at(id));
  }
  CHECK_THAT(slurp(packing), Catch::Matchers::Contains("# the last column is the grain's material id; the run's "
                                                       "materials: 0: density 2650 kg/m^3"));
  // The LAMMPS dump's type: material + 1.
  const Dump d = read_dump(dump);
  REQUIRE(d.rows.size() == want.particles.size());
  for (const auto& row : d.rows) {
    INFO("log_id " << row.at("log_id"));
    CHECK(row.at("type") == material.at(static_cast<std::int64_t>(row.at("log_id"))) + 1);
  }
  // A scene that defines both loads it with each grain's material; one without material 1 refuses it by line.
  const std::string restart = "[sample]\ngenerator = \"file\"\nfile = \"" + packing.string() +
                              "\"\nbox_x_m = 0.012\nbox_y_m = 0.012\n" + dem::test::kPaperMaterialAndWalls +
                              "[run]\nduration_s = 1e-5\n";
  const PreparedRun again = prepare_run(parse_scene(restart + dem::test::kTwinMaterial, "restart.toml"));
  std::size_t of_1 = 0;
  for (dem::MaterialId m : again.sim->world().particles.material) of_1 += m == 1;
  CHECK(of_1 == static_cast<std::size_t>(std::count(pk.material.begin(), pk.material.end(), 1)));
  CHECK_THROWS_WITH(prepare_run(parse_scene(restart, "restart.toml")),
                    Catch::Matchers::Contains("material 1 is not one of the scene's (0;"));

  // The VTP's material array: each point's, a fragment its parent's.
  const fs::path vtp = scratch("two-materials-last.vtp");
  fs::remove(vtp);
  REQUIRE(run_export(db.string() + " --format vtp --out " + vtp.string()).status == 0);
  const auto a = vtp_arrays(vtp);
  REQUIRE(a.at("id").size() == want.particles.size());
  for (std::size_t k = 0; k < a.at("id").size(); ++k) {
    INFO("id " << a.at("id")[k]);
    CHECK(a.at("material")[k] == material.at(static_cast<std::int64_t>(a.at("id")[k])));
  }
}

TEST_CASE("a VTP's velocities are the solver's: a grain thrown in free fall, v = v0 + g t at the last step",
          "[export][vtp]") {
  // One grain, far from every wall, thrown at v0 under gravity for 5 ms, no damping: central
  // differences give v(t - dt/2) = v0 + g t exactly, up to rounding (the packing's velocity is
  // v(-dt/2)); the position is x0 + v0 t + g t^2 / 2 + g t dt / 2 (the half-step sum). A
  // snapshot at step 100 has no checkpoint with it: no velocities there, said so.
  const fs::path start = scratch("thrown.txt");
  { std::ofstream(start) << "# H0 0.1\n0.05 0.05 0.05 0.002 0.1 -0.2 0.3\n"; }
  const fs::path db = run_scene("thrown", "[sample]\ngenerator = \"file\"\nfile = \"" + start.string() +
                                              "\"\nbox_x_m = 0.1\nbox_y_m = 0.1\n" + dem::test::kPaperMaterialAndWalls +
                                              "[gravity]\nacceleration_m_s2 = [0, 0, -9.81]\n[run]\nduration_s = 5e-3\n"
                                              "[output]\nsnapshot_every_steps = 100\n");
  events::LogReader log(db.string());
  const events::SnapshotInfo end = log.snapshots().back();
  const double t = end.time, dt = t / static_cast<double>(end.step);
  REQUIRE(end.step > 200);
  const fs::path vtp = scratch("thrown.vtp");
  fs::remove(vtp);
  Exported r = run_export(db.string() + " --format vtp --out " + vtp.string());
  REQUIRE(r.status == 0);
  CHECK_THAT(r.out, Catch::Matchers::Contains("velocities: of the checkpoint at step " + std::to_string(end.step)));
  auto a = vtp_arrays(vtp);
  REQUIRE(a.at("velocity").size() == 3);
  CHECK(std::abs(a.at("velocity")[0] - 0.1) <= 1e-9);
  CHECK(std::abs(a.at("velocity")[1] + 0.2) <= 1e-9);
  CHECK(std::abs(a.at("velocity")[2] - (0.3 - 9.81 * t)) <= 1e-9);
  CHECK(a.at("spin") == std::vector<double>{0, 0, 0});
  const auto grain = log.snapshot_particles(end.step).at(0);
  CHECK(close_rel(a.at("points")[2], grain.z, 1e-8));  // the log's
  CHECK(std::abs(grain.z - (0.05 + 0.3 * t - 9.81 * t * t / 2 - 9.81 * t * dt / 2)) <= 1e-9);
  CHECK(a.at("radius")[0] == 0.002);
  CHECK(a.at("material")[0] == 0);

  fs::remove(vtp);
  r = run_export(db.string() + " --step 100 --format vtp --out " + vtp.string());
  REQUIRE(r.status == 0);
  CHECK_THAT(r.out, Catch::Matchers::Contains("velocities: none in the file (the log holds velocities only in "
                                              "checkpoints ([output] checkpoint_every_steps, the start and the end), "
                                              "none at step 100)"));
  a = vtp_arrays(vtp);
  CHECK(a.count("velocity") == 0);
  CHECK(close_rel(a.at("points")[2], log.snapshot_particles(100).at(0).z, 1e-8));
}
