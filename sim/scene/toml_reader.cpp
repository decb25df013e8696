#include "scene/toml_reader.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace dem {

namespace {
// A message quotes keys and values from the file, which may be megabytes long: it stays a line.
std::string cut(const std::string& s) {
  constexpr std::size_t kMax = 200;
  std::string out =
      s.size() <= kMax ? s : s.substr(0, kMax) + "... (cut, " + std::to_string(s.size()) + " characters in all)";
  std::replace(out.begin(), out.end(), '\n', ' ');
  return out;
}
}  // namespace

void TomlReader::fail(const std::string& key, const std::string& what) const {
  throw SceneError(file_ + ": " + cut(name(key)) + ": " + cut(what));
}

const toml::node* TomlReader::get(const std::string& key) {
  used_.insert(key);
  return table_.get(key);
}

std::optional<TomlReader> TomlReader::section(const std::string& key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  if (!n->is_table()) fail(key, "expected a table [" + name(key) + "]");
  return TomlReader(*n->as_table(), file_, name(key));
}

std::optional<double> TomlReader::number(const std::string& key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  double v;
  if (n->is_floating_point()) v = n->as_floating_point()->get();
  else if (n->is_integer()) v = static_cast<double>(n->as_integer()->get());
  else fail(key, "expected a number");
  if (!std::isfinite(v)) fail(key, "expected a finite number");
  return v;
}

double TomlReader::required_number(const std::string& key) {
  auto v = number(key);
  if (!v) fail(key, "missing (a number is required)");
  return *v;
}

std::optional<std::int64_t> TomlReader::integer(const std::string& key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  if (!n->is_integer()) fail(key, "expected an integer");
  return n->as_integer()->get();
}

std::optional<bool> TomlReader::boolean(const std::string& key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  if (!n->is_boolean()) fail(key, "expected true or false");
  return n->as_boolean()->get();
}

std::optional<std::string> TomlReader::string(const std::string& key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  if (!n->is_string()) fail(key, "expected a string");
  return n->as_string()->get();
}

std::optional<Vec3> TomlReader::vector3(const std::string& key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  const toml::array* a = n->as_array();
  if (!a || a->size() != 3) fail(key, "expected an array of 3 numbers");
  Vec3 v;
  for (int k = 0; k < 3; ++k) {
    const toml::node& e = *a->get(k);
    if (e.is_floating_point()) v[k] = e.as_floating_point()->get();
    else if (e.is_integer()) v[k] = static_cast<double>(e.as_integer()->get());
    else fail(key, "expected an array of 3 numbers");
    if (!std::isfinite(v[k])) fail(key, "expected 3 finite numbers");
  }
  return v;
}

double TomlReader::positive(const std::string& key, double value) const {
  if (!(value > 0)) {
    std::ostringstream s;
    s << "must be > 0, got " << value;
    fail(key, s.str());
  }
  return value;
}

double TomlReader::non_negative(const std::string& key, double value) const {
  if (!(value >= 0)) {
    std::ostringstream s;
    s << "must be >= 0, got " << value;
    fail(key, s.str());
  }
  return value;
}

double TomlReader::in_range(const std::string& key, double value, double lo, double hi) const {
  if (!(value >= lo && value <= hi)) {
    std::ostringstream s;
    s << "must be in [" << lo << ", " << hi << "], got " << value;
    fail(key, s.str());
  }
  return value;
}

void TomlReader::reject_unknown() const {
  for (const auto& [k, v] : table_) {
    const std::string key(k.str());
    if (!used_.count(key)) fail(key, v.is_table() ? "unknown section" : "unknown key");
  }
}

}  // namespace dem
