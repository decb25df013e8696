// Typed, validated access to one TOML table that remembers which keys were read, so that any
// key nobody asked for is reported as unknown. Every message names the file and the dotted key.
#pragma once
#include <optional>
#include <set>
#include <string>
#include <toml++/toml.h>

#include "scene/scene.h"

namespace dem {

class TomlReader {
 public:
  // `asked`, if given, collects the dotted name of every value key asked for, in this table and
  // its sections: the keys the loader knows (docs/SCENES.md is checked against them).
  TomlReader(const toml::table& table, std::string file, std::string prefix, std::set<std::string>* asked = nullptr)
      : table_(table), file_(std::move(file)), prefix_(std::move(prefix)), asked_(asked) {}

  bool has(const std::string& key) const { return table_.contains(key); }
  std::optional<TomlReader> section(const std::string& key);

  std::optional<double> number(const std::string& key);
  double number(const std::string& key, double fallback) { return number(key).value_or(fallback); }
  double required_number(const std::string& key);
  std::optional<std::int64_t> integer(const std::string& key);
  std::optional<bool> boolean(const std::string& key);
  std::optional<std::string> string(const std::string& key);
  std::optional<Vec3> vector3(const std::string& key);

  // Checks on a value already read; throw SceneError naming the key.
  double positive(const std::string& key, double value) const;
  double non_negative(const std::string& key, double value) const;
  double in_range(const std::string& key, double value, double lo, double hi) const;

  // Throws for the first key of this table that was never read.
  void reject_unknown() const;
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  std::string name(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }

 private:
  const toml::node* get(const std::string& key);
  const toml::node* value(const std::string& key);  // get() for a value, not a section
  const toml::table& table_;
  std::string file_, prefix_;
  std::set<std::string> used_;
  std::set<std::string>* asked_;
};

}  // namespace dem
