#include "scene/toml_reader.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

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

// Edits (insertions, deletions, substitutions) that turn a into b.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// A misspelling rather than another word: at most 2 edits, and fewer than half the key.
bool near(const std::string& a, const std::string& b) {
  if (a.size() > b.size() + 2 || b.size() > a.size() + 2) return false;  // (and a megabyte key costs nothing)
  const std::size_t d = edit_distance(a, b);
  return d <= 2 && 2 * d < std::max(a.size(), b.size());
}

}  // namespace

const std::string& TomlReader::where(const std::string& dotted) const {
  if (origins_)
    for (const SceneOverride& o : *origins_) {
      const std::string& key = o.loader_key.empty() ? o.key : o.loader_key;
      if (key == dotted || key.rfind(dotted + ".", 0) == 0) return o.origin;
    }
  return file_;
}

void TomlReader::fail(const std::string& key, const std::string& what) const {
  // A required key reported missing may be there misspelt: name the nearest given key that
  // was not read instead.
  if (what.rfind("missing", 0) == 0 && !table_.contains(key)) {
    const toml::key* best = nullptr;
    bool table = false;
    for (const auto& [k, v] : table_)
      if (!used_.count(std::string(k.str())) && near(std::string(k.str()), key) &&
          (!best || edit_distance(std::string(k.str()), key) < edit_distance(std::string(best->str()), key)))
        best = &k, table = v.is_table();
    if (best)
      throw SceneError(where(name(std::string(best->str()))) + ": " + cut(name(std::string(best->str()))) +
                       (table ? ": unknown section" : ": unknown key") + "; did you mean " + name(key) + "?");
  }
  throw SceneError(where(name(key)) + ": " + cut(name(key)) + ": " + cut(what));
}

const toml::node* TomlReader::get(const std::string& key) {
  used_.insert(key);
  return table_.get(key);
}

const toml::node* TomlReader::value(const std::string& key) {
  if (asked_) asked_->insert(name(key));
  return get(key);
}

std::optional<TomlReader> TomlReader::section(const std::string& key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  if (!n->is_table()) fail(key, "expected a table [" + name(key) + "]");
  return TomlReader(*n->as_table(), file_, name(key), asked_, origins_);
}

std::optional<double> TomlReader::number(const std::string& key) {
  const toml::node* n = value(key);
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
  const toml::node* n = value(key);
  if (!n) return std::nullopt;
  if (!n->is_integer()) fail(key, "expected an integer");
  return n->as_integer()->get();
}

std::optional<bool> TomlReader::boolean(const std::string& key) {
  const toml::node* n = value(key);
  if (!n) return std::nullopt;
  if (!n->is_boolean()) fail(key, "expected true or false");
  return n->as_boolean()->get();
}

std::optional<std::string> TomlReader::string(const std::string& key) {
  const toml::node* n = value(key);
  if (!n) return std::nullopt;
  if (!n->is_string()) fail(key, "expected a string");
  return n->as_string()->get();
}

std::optional<Vec3> TomlReader::vector3(const std::string& key) {
  const toml::node* n = value(key);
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
    if (used_.count(key)) continue;
    std::string what = v.is_table() ? "unknown section" : "unknown key";
    // The keys asked for are the ones this table knows: suggest the nearest that is not given
    // (or, for a key set from outside the file, one the file gives: the key it meant to set).
    const bool overridden = &where(name(key)) != &file_;
    const std::string* best = nullptr;
    for (const std::string& known : used_)
      if ((overridden || !table_.contains(known)) && near(key, known) &&
          (!best || edit_distance(key, known) < edit_distance(key, *best)))
        best = &known;
    if (best) what += "; did you mean " + name(*best) + "?";
    fail(key, what);
  }
}

}  // namespace dem
