// Parses a scene file into Scene, validating every value once; each effect's section is parsed
// by its own folder (effects/registry.h). Unknown keys are errors.
#include <charconv>
#include <fstream>
#include <map>
#include <sstream>

#include "core/number_text.h"
#include "effects/registry.h"
#include "scene/scene.h"
#include "scene/toml_reader.h"

namespace dem {

std::string Scene::effect_names() const {
  std::string e = "contacts";
  if (local_damping) e += ",damping";
  if (loading) e += ",loading";
  for (const auto& fx : effects) e.append(",").append(fx->log_name());
  return e;
}

namespace {

constexpr std::int64_t kMaxInterval = 2'000'000'000;
constexpr double kMaxRadiusRatio = 50;
// toml++ builds and frees nested tables by recursion: a header of 50,000 dotted levels
// overflows the stack. Each level takes a dot, so a line (a header, a dotted key) with more
// than this many dots outside strings and comments is refused before parsing; no scene needs
// more than a few (a number has one, a key two).
constexpr int kMaxDotsPerLine = 1000;

void refuse_deep_keys(const std::string& text, const std::string& path) {
  std::istringstream in(text);
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    int dots = 0;
    char quote = 0;
    for (char c : line) {
      if (quote) {
        if (c == quote) quote = 0;
      } else if (c == '"' || c == '\'') {
        quote = c;
      } else if (c == '#') {
        break;
      } else {
        dots += c == '.';
      }
    }
    if (dots > kMaxDotsPerLine)
      throw SceneError(path + ":" + std::to_string(n) + ": " + std::to_string(dots) +
                       " dots outside strings: a key nested that deep is refused (at most " +
                       std::to_string(kMaxDotsPerLine) + ")");
  }
}

// [[materials]]: each entry a table with an id (1 .. 65535; 0 is [material]), an optional name
// and the four properties of [material], all required, and for a generated sample an optional
// fraction of its grains (read after [sample], whose generator it needs). A message names the
// entry as materials[k] (k from 0, in the file's order) and the line of its [[materials]] header.
void read_more_materials(TomlReader& top, const std::string& path, Scene& sc) {
  const toml::node* node = top.raw("materials");
  if (!node) return;
  const toml::array* entries = node->as_array();
  if (!entries || !entries->is_array_of_tables() || entries->empty())
    top.fail("materials", "expected [[materials]] tables, one per material (id, density_kg_m3, kn_N_m, ks_N_m, friction)");
  std::map<MaterialId, int> line_of;
  std::map<std::string, MaterialId> id_named;
  double fractions = 0;  // of a generated sample's grains, so far
  for (std::size_t k = 0; k < entries->size(); ++k) {
    const toml::table& t = *entries->get(k)->as_table();
    const int line = static_cast<int>(t.source().begin.line);
    const std::string where = line > 0 ? path + ":" + std::to_string(line) : path;
    TomlReader e(t, where, "materials[" + std::to_string(k) + "]", top.asked(), top.origins());
    const auto id = e.integer("id");
    if (!id) e.fail("id", "missing (an integer from 1 to 65535; 0 is [material]'s)");
    if (*id == 0) e.fail("id", "0 is [material]'s id: the ids of [[materials]] start at 1");
    if (*id < 0 || *id > 65535) e.fail("id", "must be between 1 and 65535, got " + std::to_string(*id));
    const auto mid = static_cast<MaterialId>(*id);
    if (const auto seen = line_of.find(mid); seen != line_of.end())
      e.fail("id", std::to_string(*id) + " is given twice (also by the [[materials]] entry at line " +
                       std::to_string(seen->second) + ")");
    line_of[mid] = line;
    MaterialSettings m;
    if (auto name = e.string("name")) {
      if (name->empty()) e.fail("name", "must not be empty (leave it out for none)");
      if (const auto same = id_named.find(*name); same != id_named.end())
        e.fail("name", "\"" + *name + "\" is already material " + std::to_string(same->second) + "'s name");
      id_named[*name] = mid;
      m.name = *name;
    }
    m.density = e.positive("density_kg_m3", e.required_number("density_kg_m3"));
    m.kn = e.positive("kn_N_m", e.required_number("kn_N_m"));
    m.ks = e.positive("ks_N_m", e.required_number("ks_N_m"));
    m.friction = e.non_negative("friction", e.required_number("friction"));
    if (const auto f = e.number("fraction")) {
      if (sc.sample.generator == "file")
        e.fail("fraction", "only for a generated sample (radius_growth, pluviation): a packing file gives each grain its "
                           "material");
      fractions += e.in_range("fraction", *f, 0, 1);
      if (fractions > 1 + 1e-12)
        e.fail("fraction", "takes the [[materials]] fractions to " + short_text(fractions) +
                               ", above 1 (material 0, [material], has the grains they leave)");
      sc.sample.material_fraction[mid] = *f;
    }
    e.reject_unknown();
    sc.materials[mid] = m;
  }
}

}  // namespace

std::string Scene::material_ids() const {
  std::string ids = "0";
  for (const auto& [id, m] : materials) ids += ", " + std::to_string(id);
  return ids;
}

std::string Scene::material_table() const {
  std::ostringstream o;
  auto num = [](double v) {  // the shortest text that reads back as v
    char b[40];
    return std::string(b, std::to_chars(b, b + sizeof b, v).ptr);
  };
  auto line = [&](MaterialId id, const MaterialSettings& m) {
    o << id << (m.name.empty() ? "" : " (" + m.name + ")") << ": density " << num(m.density) << " kg/m^3, kn "
      << num(m.kn) << " N/m, ks " << num(m.ks) << " N/m, friction " << num(m.friction) << "\n";
  };
  line(0, material);
  for (const auto& [id, m] : materials) line(id, m);
  return o.str();
}

Scene load_scene(const std::string& path) { return load_scene(path, {}); }

Scene load_scene(const std::string& path, const std::vector<SceneOverride>& overrides) {
  std::ifstream in(path);
  if (!in) throw SceneError(path + ": cannot open the scene file");
  std::stringstream text;
  text << in.rdbuf();
  return parse_scene(text.str(), path, overrides);
}

toml::table parse_scene_document(const std::string& text, const std::string& path) {
  refuse_deep_keys(text, path);
  try {
    return toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << path << ":" << e.source().begin.line << ":" << e.source().begin.column
      << ": malformed TOML: " << e.description();
    throw SceneError(s.str());
  }
}

Scene parse_scene(const std::string& text, const std::string& path, std::set<std::string>* keys_asked) {
  return read_scene_document(parse_scene_document(text, path), text, path, keys_asked);
}

Scene parse_scene(const std::string& text, const std::string& path, const std::vector<SceneOverride>& overrides) {
  if (overrides.empty()) return parse_scene(text, path);  // the file's own text, comments and all
  toml::table root = parse_scene_document(text, path);
  std::vector<SceneOverride> applied = overrides;  // with each loader_key, for the messages
  apply_overrides(root, applied);
  const std::string resolved = resolved_scene_text(root, path, applied);
  // The log keeps the resolved text and `dem-sim resume` reads it: it must be the same document.
  if (parse_scene_document(resolved, path) != root)
    throw std::logic_error(path + ": the scene written with the overrides does not read back the same");
  return read_scene_document(root, resolved, path, nullptr, &applied);
}

Scene read_scene_document(const toml::table& root, const std::string& text, const std::string& path,
                          std::set<std::string>* keys_asked, const std::vector<SceneOverride>* origins) {
  Scene sc;
  sc.path = path;
  sc.text = text;
  TomlReader top(root, path, "", keys_asked, origins);
  if (auto seed = top.integer("seed")) {
    if (*seed < 0) top.fail("seed", "must be >= 0");
    sc.seed = static_cast<std::uint64_t>(*seed);
  }

  auto sample = top.section("sample");
  if (!sample) top.fail("sample", "missing section [sample]");
  SampleSettings& s = sc.sample;
  s.generator = sample->string("generator").value_or("radius_growth");
  s.box_x = sample->positive("box_x_m", sample->required_number("box_x_m"));
  s.box_y = sample->positive("box_y_m", sample->required_number("box_y_m"));
  if (s.generator == "radius_growth" || s.generator == "pluviation") {
    const auto count = sample->integer("count");
    if (!count) sample->fail("count", "missing (an integer is required)");
    if (*count < 1 || *count > 50'000'000) sample->fail("count", "must be between 1 and 5e7");
    s.count = static_cast<int>(*count);
    s.radius_min = sample->positive("radius_min_m", sample->required_number("radius_min_m"));
    s.radius_max = sample->positive("radius_max_m", sample->required_number("radius_max_m"));
    if (s.radius_max < s.radius_min) sample->fail("radius_max_m", "must be >= radius_min_m");
    // The generators' time step and Verlet skin follow the smallest grain, their number of
    // growth stages the largest over it: at 1e4 a sample takes hours (50: seconds).
    if (s.radius_max > kMaxRadiusRatio * s.radius_min) {
      std::ostringstream m;
      m << s.radius_min << " m is " << s.radius_max / s.radius_min << " times below radius_max_m (at most "
        << kMaxRadiusRatio << "): the sample generators' cost grows with that ratio";
      sample->fail("radius_min_m", m.str());
    }
    if (2 * s.radius_max >= std::min(s.box_x, s.box_y))
      sample->fail("radius_max_m", "a grain does not fit in the box (2 r > box_x_m or box_y_m)");
  }
  if (s.generator == "radius_growth") {
    s.porosity = sample->in_range("porosity", sample->required_number("porosity"), 0.30, 0.95);
    s.growth_friction = sample->non_negative("growth_friction", sample->number("growth_friction", 0.0));
    s.seating_stress = sample->positive("seating_stress_Pa", sample->number("seating_stress_Pa", s.seating_stress));
  } else if (s.generator == "pluviation") {
    // Random sequential placement jams near 0.38; well below it placement is quick.
    s.column_solid_fraction = sample->in_range(
        "column_solid_fraction", sample->number("column_solid_fraction", s.column_solid_fraction), 0.01, 0.35);
    s.pluviation_gravity = sample->positive("gravity_m_s2", sample->number("gravity_m_s2", s.pluviation_gravity));
    s.settle_force_ratio = sample->in_range(
        "settle_force_ratio", sample->number("settle_force_ratio", s.settle_force_ratio), 1e-9, 0.5);
    s.settle_stiffness_factor = sample->in_range(
        "settle_stiffness_factor", sample->number("settle_stiffness_factor", s.settle_stiffness_factor), 1e-6, 1.0);
    s.settle_max_time = sample->positive("settle_max_time_s", sample->number("settle_max_time_s", s.settle_max_time));
    s.seating_stress = sample->non_negative("seating_stress_Pa", sample->number("seating_stress_Pa", 0.0));
  } else if (s.generator == "file") {
    auto file = sample->string("file");
    if (!file) sample->fail("file", "missing (generator = \"file\" needs a packing file)");
    // Relative to the scene's folder.
    const auto slash = path.find_last_of('/');
    s.file = ((*file)[0] == '/' || slash == std::string::npos) ? *file : path.substr(0, slash + 1) + *file;
  } else {
    sample->fail("generator", "expected \"radius_growth\", \"pluviation\" or \"file\", got \"" + s.generator + "\"");
  }
  sample->reject_unknown();

  auto mat = top.section("material");
  if (!mat) top.fail("material", "missing section [material]");
  sc.material.density = mat->positive("density_kg_m3", mat->required_number("density_kg_m3"));
  sc.material.kn = mat->positive("kn_N_m", mat->required_number("kn_N_m"));
  sc.material.ks = mat->positive("ks_N_m", mat->required_number("ks_N_m"));
  sc.material.friction = mat->non_negative("friction", mat->required_number("friction"));
  mat->reject_unknown();
  read_more_materials(top, path, sc);

  auto walls = top.section("walls");
  if (!walls) top.fail("walls", "missing section [walls]");
  sc.walls.kn = walls->positive("kn_N_m", walls->required_number("kn_N_m"));
  sc.walls.ks = walls->positive("ks_N_m", walls->required_number("ks_N_m"));
  sc.walls.friction = walls->non_negative("friction", walls->required_number("friction"));
  for (std::size_t k = 0; k < BoxWalls::names.size(); ++k)
    if (auto one = walls->section(BoxWalls::names[k])) {
      WallSettings each = sc.walls;
      each.kn = one->positive("kn_N_m", one->number("kn_N_m", each.kn));
      each.ks = one->positive("ks_N_m", one->number("ks_N_m", each.ks));
      each.friction = one->non_negative("friction", one->number("friction", each.friction));
      one->reject_unknown();
      sc.wall_override[k] = each;
    }
  walls->reject_unknown();

  if (auto load = top.section("loading")) {
    LoadingSettings l;
    l.platen_velocity = load->positive("platen_velocity_m_s", load->required_number("platen_velocity_m_s"));
    l.end_strain = load->in_range("end_strain", load->required_number("end_strain"), 1e-9, 0.9);
    if (auto p = load->string("platens")) {
      if (*p == "both") l.both_platens = true;
      else if (*p != "top") load->fail("platens", "expected \"top\" or \"both\", got \"" + *p + "\"");
    }
    load->reject_unknown();
    sc.loading = l;
  }
  if (auto damp = top.section("damping")) {
    const double a = damp->required_number("local");
    if (!(a >= 0 && a < 1)) damp->fail("local", "must be in [0, 1)");
    sc.local_damping = a;
    damp->reject_unknown();
  }
  for (const EffectType& type : effect_types())
    if (auto section = top.section(type.section)) sc.effects.push_back(type.parse(*section));
  if (auto run = top.section("run")) {
    if (auto d = run->number("duration_s")) sc.duration = run->positive("duration_s", *d);
    if (sc.duration && sc.loading)
      run->fail("duration_s", "conflicts with [loading], which ends the run at loading.end_strain; give one of them");
    run->reject_unknown();
  }
  if (s.generator == "pluviation" && !sc.local_damping)
    top.fail("damping", "generator = \"pluviation\" needs [damping] local: the grains settle under local damping");
  if (!sc.loading && !sc.duration)
    top.fail("run", "nothing ends the run: give [loading] end_strain or [run] duration_s");
  if (auto nb = top.section("neighbour")) {
    if (auto skin = nb->number("skin_m")) sc.skin = nb->positive("skin_m", *skin);
    if (auto sort = nb->boolean("spatial_sort")) sc.spatial_sort = *sort;
    if (auto local = nb->boolean("local_updates")) sc.local_updates = *local;
    nb->reject_unknown();
  }
  if (auto ts = top.section("timestep")) {
    sc.timestep.safety_factor = ts->positive("safety_factor", ts->number("safety_factor", TimeStepSettings::kDefaultSafety));
    if (auto f = ts->number("fixed_s")) {
      if (ts->has("safety_factor"))
        ts->fail("fixed_s", "conflicts with safety_factor (a fixed step ignores the estimate); give one of them");
      sc.timestep.fixed = ts->positive("fixed_s", *f);
    }
    if (auto m = ts->boolean("mass_scaling")) sc.timestep.mass_scaling = *m;
    ts->reject_unknown();
  }
  if (auto out = top.section("output")) {
    // Intervals are ints: a larger value would wrap (4294967296 became 0, a division by zero).
    if (auto m = out->integer("macro_every_steps")) {
      if (*m < 1 || *m > kMaxInterval) out->fail("macro_every_steps", "must be between 1 and 2e9");
      sc.output.macro_every_steps = static_cast<int>(*m);
    }
    if (auto m = out->integer("snapshot_every_steps")) {
      if (*m < 0 || *m > kMaxInterval)
        out->fail("snapshot_every_steps", "must be between 0 (first and last only) and 2e9");
      sc.output.snapshot_every_steps = static_cast<int>(*m);
    }
    if (auto e = out->number("snapshot_every_strain")) {
      if (!sc.loading) out->fail("snapshot_every_strain", "needs [loading]: a run without a platen has no strain");
      sc.output.snapshot_every_strain = out->in_range("snapshot_every_strain", *e, 1e-6, 0.9);
    }
    if (auto c = out->boolean("snapshot_contacts")) sc.output.snapshot_contacts = *c;
    if (auto m = out->integer("checkpoint_every_steps")) {
      if (*m < 0 || *m > kMaxInterval) out->fail("checkpoint_every_steps", "must be between 0 (no checkpoints) and 2e9");
      sc.output.checkpoint_every_steps = static_cast<int>(*m);
    }
    out->reject_unknown();
  }
  top.reject_unknown();
  return sc;
}

}  // namespace dem
