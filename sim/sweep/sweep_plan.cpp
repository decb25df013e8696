#include "sweep/sweep_plan.h"

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "scene/scene.h"
#include "scene/scene_overrides.h"
#include "scene/toml_reader.h"

namespace dem {

namespace {

namespace fs = std::filesystem;

// A node as the TOML text of a value: 3e7 prints 30000000.0, a string with its quotes.
std::string value_text(const toml::node& n) {
  toml::table t;
  t.insert("v", n);
  std::ostringstream s;
  s << t;
  std::string v = s.str().substr(4);  // "v = "
  while (!v.empty() && (v.back() == '\n' || v.back() == ' ')) v.pop_back();
  return v;
}

// The leaves of a table as dotted keys, in the table's (alphabetical) order; a table's key is
// a section on the way, anything else a leaf.
void leaves(const toml::table& t, const std::string& prefix, std::vector<std::pair<std::string, const toml::node*>>& out) {
  for (const auto& [k, v] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (v.is_table()) leaves(*v.as_table(), key, out);
    else out.emplace_back(key, &v);
  }
}

std::string slurp(const std::string& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw SceneError(path + ": cannot open the " + what);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

SweepPlan plan_sweep(const std::string& path) {
  SweepPlan plan;
  plan.path = path;
  const toml::table root = parse_scene_document(slurp(path, "sweep file"), path);
  TomlReader top(root, path, "");
  const auto scene = top.string("scene");
  if (!scene) top.fail("scene", "missing (the base scene file, relative to this file)");
  const fs::path here = fs::path(path).parent_path();
  plan.base_scene = fs::path(*scene).is_absolute() ? *scene : (here / *scene).lexically_normal().string();
  auto vary = top.section("vary");
  if (!vary) top.fail("vary", "missing section [vary] (dotted scene keys, each with a list of values)");
  auto set = top.section("set");
  const toml::node* zip = top.raw("zip");
  top.reject_unknown();

  // The fixed overrides.
  std::vector<SceneOverride> fixed;
  if (set) {
    std::vector<std::pair<std::string, const toml::node*>> s;
    leaves(*root["set"].as_table(), "", s);
    for (const auto& [k, v] : s) fixed.push_back({k, value_text(*v), path + " [set]"});
  }

  // The axes: one per varied key, or one per zip group.
  std::vector<std::pair<std::string, const toml::node*>> varied;
  leaves(*root["vary"].as_table(), "", varied);
  if (varied.empty()) top.fail("vary", "no keys to vary (give e.g. crushing.strength_Pa = [3e7, 6e7])");
  std::map<std::string, const toml::array*> lists;
  for (const auto& [k, v] : varied) {
    if (!v->is_array()) top.fail("vary." + k, "expected a list of values, e.g. [3e7, 6e7]");
    if (v->as_array()->empty()) top.fail("vary." + k, "an empty list (give at least one value)");
    lists[k] = v->as_array();
  }
  std::vector<std::vector<std::string>> axes;  // each axis: the keys that move together
  std::map<std::string, std::size_t> axis_of;
  if (zip) {
    const toml::array* groups = zip->as_array();
    auto bad = [&] { top.fail("zip", "expected a list of key lists, e.g. [[\"bonds.tensile_strength_Pa\", \"bonds.shear_strength_Pa\"]]"); };
    if (!groups) bad();
    for (const toml::node& g : *groups) {
      if (!g.is_array() || g.as_array()->size() < 2) bad();
      std::vector<std::string> keys;
      for (const toml::node& k : *g.as_array()) {
        if (!k.is_string()) bad();
        const std::string key = k.as_string()->get();
        if (!lists.count(key)) top.fail("zip", "\"" + key + "\" is not a key of [vary]");
        if (axis_of.count(key)) top.fail("zip", "\"" + key + "\" is in two groups");
        if (lists[key]->size() != lists[keys.empty() ? key : keys[0]]->size())
          top.fail("zip", "\"" + key + "\" has " + std::to_string(lists[key]->size()) + " values and \"" + keys[0] +
                              "\" " + std::to_string(lists[keys[0]]->size()) + ": a zip group's lists go together, value by value");
        axis_of[key] = axes.size();
        keys.push_back(key);
      }
      axes.push_back(keys);
    }
  }
  // Axes in the order of their first key; the keys in that order too.
  std::vector<std::vector<std::string>> ordered;
  std::vector<bool> placed(axes.size(), false);
  for (const auto& [k, v] : varied) {
    if (!axis_of.count(k)) ordered.push_back({k});
    else if (!placed[axis_of[k]]) placed[axis_of[k]] = true, ordered.push_back(axes[axis_of[k]]);
  }
  for (const auto& a : ordered)
    for (const auto& k : a) plan.keys.push_back(k);

  std::size_t count = 1;
  for (const auto& a : ordered) count *= lists[a[0]]->size();
  const std::size_t width = std::max<std::size_t>(3, std::to_string(count - 1).size());
  const std::string base_text = slurp(plan.base_scene, "base scene (sweep file: " + path + ", key scene)");
  const fs::path base_dir = fs::path(plan.base_scene).parent_path();
  for (std::size_t i = 0; i < count; ++i) {
    SweepPoint p;
    const std::string number = std::to_string(i);
    p.id.append("p").append(width - number.size(), '0').append(number);
    std::vector<SceneOverride> o = fixed;
    std::size_t rest = i;
    std::vector<std::size_t> index(ordered.size());
    for (std::size_t a = ordered.size(); a-- > 0;) {
      const std::size_t n = lists[ordered[a][0]]->size();
      index[a] = rest % n;
      rest /= n;
    }
    for (std::size_t a = 0; a < ordered.size(); ++a)
      for (const std::string& k : ordered[a]) {
        const std::string v = value_text(*lists[k]->get(index[a]));
        p.values.push_back(v);
        o.push_back({k, v, path + " [vary] " + k + " = " + v});
      }
    // A packing file relative to the file that names it (the sweep file or the base scene):
    // the point's scene lives in another folder, so it gets the absolute path.
    toml::table doc = parse_scene_document(base_text, plan.base_scene);
    apply_overrides(doc, o);
    if (const auto* f = doc["sample"]["file"].as_string(); f && !fs::path(f->get()).is_absolute()) {
      bool ours = false;
      for (const SceneOverride& x : o) ours = ours || x.key == "sample.file";
      const fs::path abs = fs::absolute((ours ? here : base_dir) / f->get()).lexically_normal();
      std::ostringstream q;
      q << toml::value<std::string>(abs.string());
      o.push_back({"sample.file", q.str(), ours ? path : plan.base_scene});
    }
    p.scene_text = parse_scene(base_text, plan.base_scene, o).text;  // validated: SceneError names the key
    plan.points.push_back(std::move(p));
  }
  return plan;
}

}  // namespace dem
