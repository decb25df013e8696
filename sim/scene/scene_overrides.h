// Dotted scene keys set from outside the file (`dem-sim run|check SCENE --set key=value`, a
// sweep's [vary] values): applied to the parsed TOML document before the loader reads it, so
// they are validated exactly like the file's own keys, and a message about one names where
// it came from. The resolved scene (the document with the overrides in) is what the log keeps.
#pragma once
#include <set>
#include <string>
#include <vector>
#include <toml++/toml.h>

namespace dem {

struct SceneOverride {
  std::string key;     // dotted: "crushing.strength_Pa", "seed", "materials.1.friction"
  std::string value;   // TOML value text: 3e7, "file", true, [0, 0, -9.81]; a bare word is a string
  std::string origin;  // what a message names instead of the file, e.g. "demo.toml --set crushing.strength_Pa=3e7"
  // The loader's name for the key, set by apply_overrides: `key`, except in an array of tables
  // ("materials.1.friction" is "materials[0].friction" when id 1 is the file's first entry).
  std::string loader_key = {};
};

// "key=value" as given to --set. Throws SceneError for a missing '=' or an empty key.
SceneOverride parse_set_option(const std::string& text, const std::string& scene_path);

// The value text as a TOML value (a bare word that is not TOML becomes a string).
toml::table override_value(const SceneOverride& o);  // {"v": value}

// Sets each key in `root`, creating the tables on its way, and fills each loader_key; throws
// SceneError (naming the override's origin) when a part of the key is a value, not a table.
// In an array of tables ([[materials]]) the part after the array's name picks an entry by its
// `id` (an integer) or else its `name`, as packing files, logs and messages call a material
// (its place in the file is incidental): materials.1.friction, materials.soft.kn_N_m. No
// entry is made that way, and an entry's `id` is not set (it is what picks it).
void apply_overrides(toml::table& root, std::vector<SceneOverride>& overrides);

// The document as TOML text again, exact for every number (toml++ writes 17 digits), headed
// by comments naming the file and the overrides. Comments of the original are not kept.
std::string resolved_scene_text(const toml::table& root, const std::string& path,
                                const std::vector<SceneOverride>& overrides);

// The loader in two halves, for a caller that edits the document in between (the sweep):
// the TOML parsed (SceneError for malformed text), and the document read and validated into a
// Scene whose text is `text`; `origins` as in TomlReader.
toml::table parse_scene_document(const std::string& text, const std::string& path);
struct Scene;
Scene read_scene_document(const toml::table& root, const std::string& text, const std::string& path,
                          std::set<std::string>* keys_asked = nullptr,
                          const std::vector<SceneOverride>* origins = nullptr);

}  // namespace dem
