// The run log's SQL, generated from the manifest. The DDL is laid out as version 1's was
// written by hand (lines filled to 94 characters), so that every log keeps the same text.
#include "log_schema.h"

#include <vector>

namespace dem::events {
namespace {

constexpr std::size_t kLineWidth = 94;

// CREATE TABLE name(...) on one line if it fits, else its items filled onto indented lines.
std::string create_table(const Table& t) {
  std::string tail = ")";
  std::vector<std::string> parts;
  for (const Column& c : t.columns) parts.push_back(std::string(c.name) + " " + std::string(c.sql));
  if (!t.key.empty()) parts.emplace_back(t.key);
  if (t.without_rowid) tail += " WITHOUT ROWID";
  tail += ";";
  const std::string head = "CREATE TABLE " + std::string(t.name) + "(";
  std::string one_line;
  for (const std::string& p : parts) one_line += (one_line.empty() ? "" : ", ") + p;
  if (head.size() + one_line.size() + tail.size() <= kLineWidth) return head + one_line + tail + "\n";
  std::string out = head, line;
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const std::string item = parts[k] + (k + 1 < parts.size() ? "," : tail);
    if (!line.empty() && line.size() + 1 + item.size() > kLineWidth) {
      out += "\n" + line;
      line.clear();
    }
    line += (line.empty() ? "  " : " ") + item;
  }
  return out + "\n" + line + "\n";
}

std::string column_list(const Table& t) {
  std::string out;
  for (const Column& c : t.columns) out += (out.empty() ? "" : ", ") + std::string(c.name);
  return out;
}

}  // namespace

const std::string& schema_ddl() {
  static const std::string ddl = [] {
    std::string s;
    for (const Table* t : kTables) {
      s += create_table(*t);
      for (const Index& i : kIndexes)
        if (i.table == t)
          s += "CREATE INDEX " + std::string(i.name) + " ON " + std::string(t->name) + "(" + std::string(i.columns) +
               ");\n";
    }
    return s;
  }();
  return ddl;
}

// SQLite stores a table made by CREATE TABLE IF NOT EXISTS as "CREATE TABLE name(...)": the
// same text as when the log was created with it.
const std::string& schema_additions_ddl() {
  static const std::string ddl = [] {
    std::string s;
    for (const Table* t : kTables)
      if (t->added_within_version) s += "CREATE TABLE IF NOT EXISTS " + create_table(*t).substr(std::string_view("CREATE TABLE ").size());
    return s;
  }();
  return ddl;
}

std::string insert_sql(const Table& t, std::string_view verb) {
  std::string params;
  for (std::size_t k = 1; k <= t.columns.size(); ++k) params += (k == 1 ? "?" : ", ?") + std::to_string(k);
  return std::string(verb) + " INTO " + std::string(t.name) + "(" + column_list(t) + ") VALUES(" + params + ")";
}

std::string select_sql(const Table& t, std::string_view rest) {
  return "SELECT " + column_list(t) + " FROM " + std::string(t.name) + std::string(rest);
}

}  // namespace dem::events
