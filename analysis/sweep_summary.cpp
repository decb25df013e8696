#include "sweep_summary.h"

#include <sqlite3.h>

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <vector>

#include "gnuplot.h"
#include "log_reader.h"
#include "report_files.h"
#include "sweep_headlines.h"
#include "text_formats.h"

namespace dem::analysis {

namespace fs = std::filesystem;

namespace {

// The scalars of a JSON document (summary.json), nested keys joined by dots; arrays skipped.
class Flatten {
 public:
  explicit Flatten(const std::string& s) : s_(s) {}
  std::vector<std::pair<std::string, std::string>> run() {
    value("");
    return out_;
  }

 private:
  void ws() { while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_; }
  std::string string() {
    std::string v;
    ++i_;  // "
    while (i_ < s_.size() && s_[i_] != '"') {
      if (s_[i_] == '\\' && i_ + 1 < s_.size()) {
        ++i_;
        v += s_[i_] == 'n' ? '\n' : s_[i_];
        if (s_[i_] == 'u') i_ += 4;
      } else v += s_[i_];
      ++i_;
    }
    ++i_;
    return v;
  }
  void value(const std::string& name) {
    ws();
    if (i_ >= s_.size()) return;
    const char c = s_[i_];
    if (c == '{') {
      ++i_;
      for (ws(); i_ < s_.size() && s_[i_] != '}'; ws()) {
        if (s_[i_] == ',') { ++i_; continue; }
        const std::string k = string();
        ws();
        ++i_;  // :
        value(name.empty() ? k : name + "." + k);
      }
      ++i_;
    } else if (c == '[') {  // not a scalar: skipped
      int depth = 0;
      bool in_string = false;
      for (; i_ < s_.size(); ++i_) {
        const char d = s_[i_];
        if (in_string) { if (d == '\\') ++i_; else if (d == '"') in_string = false; continue; }
        if (d == '"') in_string = true;
        else if (d == '[' || d == '{') ++depth;
        else if ((d == ']' || d == '}') && --depth == 0) { ++i_; break; }
      }
    } else if (c == '"') {
      out_.emplace_back(name, string());
    } else {
      const std::size_t from = i_;
      while (i_ < s_.size() && s_[i_] != ',' && s_[i_] != '}' && s_[i_] != ']' && !std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
      std::string v = s_.substr(from, i_ - from);
      out_.emplace_back(name, v == "null" ? "" : v);
    }
  }
  const std::string& s_;
  std::size_t i_ = 0;
  std::vector<std::pair<std::string, std::string>> out_;
};

bool is_number(const std::string& v, double& x) {
  if (v.empty()) return false;
  char* end = nullptr;
  x = std::strtod(v.c_str(), &end);
  return end == v.c_str() + v.size();
}

void exec(sqlite3* db, const std::string& sql) {
  char* err = nullptr;
  if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string m = err ? err : "error";
    sqlite3_free(err);
    throw std::runtime_error("summary.db: " + m);
  }
}

std::string sql_name(const std::string& n) {
  std::string q = "\"";
  for (char c : n) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

}  // namespace

int analyze_sweep(const std::string& dir, const std::string& out, const AnalyzeOptions& opt, bool plots) {
  std::ifstream manifest(fs::path(dir) / "manifest.csv");
  std::string line;
  if (!manifest || !std::getline(manifest, line))
    throw std::runtime_error(dir + ": no manifest.csv (not a dem-sim sweep folder)");
  const std::vector<std::string> head = text::csv_fields(line);
  if (head.size() < 3 || head[0] != "id") throw std::runtime_error(dir + "/manifest.csv: not a sweep manifest");
  const std::vector<std::string> keys(head.begin() + 1, head.end() - 2);
  struct Row {
    std::vector<std::string> fields;  // id, values, status
    std::vector<std::pair<std::string, std::string>> scalars;
    std::vector<std::pair<double, double>> curve;  // strain, stress [Pa]
  };
  std::vector<Row> rows;
  std::vector<std::string> names;  // every scalar name, first seen first
  std::map<std::string, bool> known;
  while (std::getline(manifest, line)) {
    const auto f = text::csv_fields(line);
    if (f.size() != head.size()) continue;
    Row r;
    r.fields.assign(f.begin(), f.end() - 1);  // without the reason
    const fs::path db = fs::path(dir) / "points" / f[0] / "run.db";
    if (fs::exists(db)) {
      events::LogReader log(db.string());
      const Report report = analyze(log, opt);
      const fs::path pd = fs::path(out) / "points" / f[0];
      fs::create_directories(pd);
      write_report(report, opt, pd.string(), false);
      r.scalars = Flatten(text::file_text(pd / "summary.json")).run();
      for (const auto& m : log.macro()) r.curve.emplace_back(m.strain, m.stress_zz);
      for (const auto& [k, v] : r.scalars)
        if (!known[k]) known[k] = true, names.push_back(k);
    }
    rows.push_back(std::move(r));
  }
  fs::create_directories(out);
  std::vector<std::string> cols = {"id"};
  cols.insert(cols.end(), keys.begin(), keys.end());
  cols.push_back("status");
  cols.insert(cols.end(), names.begin(), names.end());
  auto cells = [&](const Row& r) {
    std::vector<std::string> c = r.fields;
    std::map<std::string, std::string> s(r.scalars.begin(), r.scalars.end());
    for (const auto& n : names) c.push_back(s.count(n) ? s[n] : "");
    return c;
  };
  {
    std::ofstream csvf(fs::path(out) / "summary.csv");
    for (std::size_t i = 0; i < cols.size(); ++i) csvf << (i ? "," : "") << text::csv_field(cols[i]);
    csvf << "\n";
    for (const Row& r : rows) {
      const auto c = cells(r);
      for (std::size_t i = 0; i < c.size(); ++i) csvf << (i ? "," : "") << text::csv_field(c[i]);
      csvf << "\n";
    }
  }
  const fs::path dbp = fs::path(out) / "summary.db";
  fs::remove(dbp);
  sqlite3* db = nullptr;
  if (sqlite3_open(dbp.string().c_str(), &db) != SQLITE_OK) throw std::runtime_error(dbp.string() + ": cannot create");
  try {
    // A column is REAL when every point's value is a number (or missing), TEXT otherwise.
    std::vector<bool> real(cols.size(), true);
    for (const Row& r : rows) {
      const auto c = cells(r);
      for (std::size_t i = 0; i < c.size(); ++i) {
        double x;
        if (!c[i].empty() && !is_number(c[i], x)) real[i] = false;
      }
    }
    real[0] = false;
    std::string create = "CREATE TABLE points(", insert = "INSERT INTO points VALUES(";
    for (std::size_t i = 0; i < cols.size(); ++i) {
      create += (i ? ", " : "") + sql_name(cols[i]) + (real[i] ? " REAL" : " TEXT");
      insert += i ? ", ?" : "?";
    }
    exec(db, create + ")");
    exec(db, "BEGIN");
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(db, (insert + ")").c_str(), -1, &st, nullptr);
    for (const Row& r : rows) {
      const auto c = cells(r);
      for (std::size_t i = 0; i < c.size(); ++i) {
        double x;
        if (c[i].empty()) sqlite3_bind_null(st, static_cast<int>(i + 1));
        else if (real[i] && is_number(c[i], x)) sqlite3_bind_double(st, static_cast<int>(i + 1), x);
        else sqlite3_bind_text(st, static_cast<int>(i + 1), c[i].c_str(), -1, SQLITE_TRANSIENT);
      }
      sqlite3_step(st);
      sqlite3_reset(st);
    }
    sqlite3_finalize(st);
    exec(db, "COMMIT");
  } catch (...) {
    sqlite3_close(db);
    throw;
  }
  sqlite3_close(db);

  std::vector<SweepPointSummary> summaries;
  for (const Row& r : rows)
    summaries.push_back({r.fields[0], std::vector<std::string>(r.fields.begin() + 1, r.fields.end() - 1),
                         std::map<std::string, std::string>(r.scalars.begin(), r.scalars.end())});
  write_headlines(keys, summaries, out, plots);

  // The overlay: every point's stress-strain curve, coloured by the first varied key.
  fs::create_directories(fs::path(out) / "curves");
  std::string plot;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const Row& r = rows[k];
    if (r.curve.empty()) continue;
    std::ofstream c(fs::path(out) / "curves" / (r.fields[0] + ".csv"));
    c << "strain,stress_zz_MPa\n";
    for (const auto& [e, s] : r.curve) c << e << "," << s / 1e6 << "\n";
    double v = static_cast<double>(k);
    if (!keys.empty()) is_number(r.fields[1], v);
    plot += std::string(plot.empty() ? "plot " : ", \\\n     ") + "'curves/" + r.fields[0] +
            ".csv' using 1:2 with lines lw 2 lc palette cb " + std::to_string(v) + " title '" + r.fields[0] + "'";
  }
  if (plots && !plot.empty() && plot::gnuplot_available()) {
    const std::string by = keys.empty() ? "point" : keys[0];
    const std::string body = "set datafile separator ','\nset key outside right\nset xlabel 'axial strain'\n"
                             "set ylabel 'axial stress [MPa]'\nset cblabel '" + by + "'\n"
                             "set title 'stress-strain of every point, coloured by " + by + "'\n" + plot + "\n";
    fs::create_directories(fs::path(out) / "gnuplot");
    std::ofstream(fs::path(out) / "gnuplot" / "stress_strain_overlay.gp")
        << plot::gnuplot_two_terminals("stress_strain_overlay", body);
    plot::run_gnuplot(out, "gnuplot/stress_strain_overlay.gp", "gnuplot/stress_strain_overlay.log");
  }
  return static_cast<int>(rows.size());
}

}  // namespace dem::analysis
