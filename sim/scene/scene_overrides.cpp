#include "scene/scene_overrides.h"

#include <algorithm>
#include <cctype>
#include <sstream>

#include "scene/scene.h"

namespace dem {

namespace {

std::vector<std::string> split_key(const std::string& key) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(key);
  while (std::getline(in, part, '.')) parts.push_back(part);
  if (!key.empty() && key.back() == '.') parts.push_back("");
  return parts;
}

// The entry of an array of tables that `selector` names: the one whose id is that integer, or
// else the one of that name. Throws SceneError naming the override and the entries there are.
std::size_t pick_entry(const toml::array& entries, const std::string& selector, const SceneOverride& o,
                       const std::string& walked) {
  const bool number = !selector.empty() && selector.size() < 19 &&
                      std::all_of(selector.begin(), selector.end(), [](unsigned char c) { return std::isdigit(c); });
  std::string known;
  for (std::size_t k = 0; k < entries.size(); ++k) {
    const toml::table& e = *entries.get(k)->as_table();
    const auto id = e["id"].value<std::int64_t>();
    const auto name = e["name"].value<std::string>();
    if (number ? id && *id == std::stoll(selector) : name && *name == selector) return k;
    known += (known.empty() ? "" : ", ") + (id ? std::to_string(*id) : std::string("?")) + (name ? " (" + *name + ")" : "");
  }
  throw SceneError(o.origin + ": " + walked + "." + selector + ": no [[" + walked + "]] entry has " +
                   (number ? "id " : "the name ") + selector + " (the file's: " + known +
                   "); an entry is picked by its id or its name, and --set makes none");
}

}  // namespace

SceneOverride parse_set_option(const std::string& text, const std::string& scene_path) {
  const auto eq = text.find('=');
  SceneOverride o;
  o.origin = scene_path + " --set " + text;
  if (eq == std::string::npos) throw SceneError(o.origin + ": expected key=value, e.g. crushing.strength_Pa=3e7");
  auto trim = [](std::string s) {
    const auto a = s.find_first_not_of(" \t"), b = s.find_last_not_of(" \t");
    return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
  };
  o.key = trim(text.substr(0, eq));
  o.value = trim(text.substr(eq + 1));
  return o;
}

toml::table override_value(const SceneOverride& o) {
  try {
    return toml::parse("v = " + o.value);
  } catch (const toml::parse_error&) {
    // Not a TOML value: taken as a string (sample.generator=file); the loader checks its type.
    toml::table t;
    t.insert("v", o.value);
    return t;
  }
}

void apply_overrides(toml::table& root, std::vector<SceneOverride>& overrides) {
  for (SceneOverride& o : overrides) {
    const std::vector<std::string> parts = split_key(o.key);
    for (const std::string& p : parts)
      if (p.empty()) throw SceneError(o.origin + ": '" + o.key + "' is not a dotted key (an empty part)");
    if (parts.empty()) throw SceneError(o.origin + ": the key is empty");
    toml::table* t = &root;
    std::string walked;  // the loader's name of the table t is
    bool in_entry = false;
    for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
      walked += (walked.empty() ? "" : ".") + parts[i];
      toml::node* n = t->get(parts[i]);
      if (n && n->is_array_of_tables()) {  // [[materials]]: the next part picks the entry
        if (i + 2 >= parts.size())
          throw SceneError(o.origin + ": " + o.key + " is a whole [[" + walked + "]] entry; set one of its keys (e.g. " +
                           o.key + ".friction=0.3)");
        const std::size_t k = pick_entry(*n->as_array(), parts[i + 1], o, walked);
        walked.append("[").append(std::to_string(k)).append("]");
        t = n->as_array()->get(k)->as_table();
        in_entry = true;
        ++i;
        continue;
      }
      if (!n) n = &t->insert(parts[i], toml::table{}).first->second;
      if (!n->is_table()) throw SceneError(o.origin + ": " + walked + " is a value, not a section");
      t = n->as_table();
    }
    if (in_entry && parts.back() == "id")
      throw SceneError(o.origin + ": " + o.key + ": an entry's id is what picks it; give the entry its new id in the file");
    o.loader_key = (walked.empty() ? "" : walked + ".") + parts.back();
    const toml::table v = override_value(o);
    t->insert_or_assign(parts.back(), *v.get("v"));
  }
}

std::string resolved_scene_text(const toml::table& root, const std::string& path,
                                const std::vector<SceneOverride>& overrides) {
  std::ostringstream s;
  s << "# " << path << " resolved by dem-sim with";
  for (const SceneOverride& o : overrides) {
    std::string v = o.value;  // a comment is one line
    for (char& c : v)
      if (c == '\n' || c == '\r') c = ' ';
    s << " " << o.key << "=" << v;
  }
  s << "\n# (the file's keys with these values set, written again by toml++: its comments are not kept)\n"
    << root << "\n";
  return s.str();
}

}  // namespace dem
