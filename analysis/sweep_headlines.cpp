#include "sweep_headlines.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>

#include "gnuplot.h"
#include "text_formats.h"

namespace dem::analysis {

namespace fs = std::filesystem;

namespace {

bool number(const std::string& v, double& x) {
  if (v.empty()) return false;
  char* end = nullptr;
  x = std::strtod(v.c_str(), &end);
  return end == v.c_str() + v.size();
}

double number_or_zero(const std::string& v) {
  double x = 0;
  return number(v, x) ? x : 0;
}

// summary.json's own precision (10 significant digits), so that a group of one reads back as its point.
std::string digits(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", x);
  return b;
}

// A gnuplot single-quoted string.
std::string gp_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

std::vector<std::string> join_values(const SweepPointSummary& p, const std::vector<std::size_t>& keys) {
  std::vector<std::string> v;
  for (std::size_t k : keys) v.push_back(p.values[k]);
  return v;
}

}  // namespace

bool is_replicate_key(const std::string& key) { return key == "seed" || key == "sample.file"; }

HeadlineLayout headline_layout(const std::vector<std::string>& keys, const std::vector<SweepPointSummary>& points) {
  HeadlineLayout l;
  std::vector<std::size_t> params;
  for (std::size_t k = 0; k < keys.size(); ++k)
    if (!is_replicate_key(keys[k])) params.push_back(k);
  std::size_t best_count = 0;
  for (std::size_t k : params) {
    std::set<std::string> distinct;
    bool numeric = true;
    for (const auto& p : points) {
      double x;
      distinct.insert(p.values[k]);
      numeric = numeric && number(p.values[k], x);
    }
    if (!l.has_x || (numeric && !l.x_numeric) || (numeric == l.x_numeric && distinct.size() > best_count)) {
      l.has_x = true, l.x = k, l.x_numeric = numeric, best_count = distinct.size();
    }
  }
  for (std::size_t k : params) {
    if (k == l.x) continue;
    std::map<std::string, std::set<std::string>> by_x;
    for (const auto& p : points) by_x[p.values[l.x]].insert(p.values[k]);
    const bool tied = std::all_of(by_x.begin(), by_x.end(), [](const auto& e) { return e.second.size() == 1; });
    (tied ? l.tied : l.series).push_back(k);
  }
  return l;
}

std::vector<HeadlineGroup> headline_groups(const HeadlineLayout& l, const std::vector<SweepPointSummary>& points,
                                           const std::string& key) {
  // The x values' places: ascending for a number, first seen for text.
  std::vector<std::string> xs;
  for (const auto& p : points) {
    const std::string x = l.has_x ? p.values[l.x] : "";
    if (std::find(xs.begin(), xs.end(), x) == xs.end()) xs.push_back(x);
  }
  if (l.x_numeric)
    std::stable_sort(xs.begin(), xs.end(), [](const std::string& a, const std::string& b) {
      return number_or_zero(a) < number_or_zero(b);
    });
  std::vector<std::vector<std::string>> series;  // the series keys' values, first seen first
  std::map<std::pair<int, int>, HeadlineGroup> groups;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const SweepPointSummary& p = points[i];
    const auto s = join_values(p, l.series);
    auto it = std::find(series.begin(), series.end(), s);
    if (it == series.end()) it = series.insert(series.end(), s);
    const int si = static_cast<int>(it - series.begin()) + 1;
    const std::string x = l.has_x ? p.values[l.x] : "";
    const int xi = static_cast<int>(std::find(xs.begin(), xs.end(), x) - xs.begin());
    HeadlineGroup& g = groups[{si, xi}];
    g.series = si, g.x_index = xi;
    g.points.push_back(i);
    const auto status = p.scalars.find("run.status"), value = p.scalars.find(key);
    double v;
    if (status != p.scalars.end() && status->second == "completed" && value != p.scalars.end() && number(value->second, v))
      g.with_value.push_back(i);
  }
  std::vector<HeadlineGroup> out;
  for (auto& [where, g] : groups) {
    std::vector<double> v;
    for (std::size_t i : g.with_value) v.push_back(number_or_zero(points[i].scalars.at(key)));
    std::sort(v.begin(), v.end());
    if (!v.empty()) {
      const std::size_t n = v.size();
      g.min = v.front(), g.max = v.back();
      g.median = n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
    }
    out.push_back(g);
  }
  return out;  // the map's order: series, then x
}

const std::vector<Headline>& headlines() {
  static const std::vector<Headline> h = {
      {"first_crush.stress_zz_Pa", "first-crush stress", "MPa", 1e-6},
      {"first_crush.strain", "first-crush strain", "-", 1},
      {"tenth_crush.stress_zz_Pa", "tenth-crush stress", "MPa", 1e-6},
      {"peak.stress_zz_Pa", "peak stress", "MPa", 1e-6},
      {"peak.strain", "strain at the peak", "-", 1},
      {"counts.crushes", "crushes", "-", 1},
      {"counts.bond_breaks", "bond breaks", "-", 1},
      {"band.width_mean_diameters", "band width", "mean diameters", 1},
      {"band.centre_m", "band centre above the bottom platen", "mm", 1e3},
      {"band.share_inside", "share of crushes in the band", "-", 1},
      {"front.dz_dstrain_m", "crush front dz/dstrain", "m", 1},
      {"K0.value", "K0", "-", 1},
  };
  return h;
}

std::vector<std::string> write_headlines(const std::vector<std::string>& keys, const std::vector<SweepPointSummary>& points,
                                         const std::string& out, bool plots) {
  const HeadlineLayout l = headline_layout(keys, points);
  std::vector<std::size_t> shown = l.series;  // the CSV's parameter columns: series keys, x, tied keys
  if (l.has_x) shown.push_back(l.x);
  shown.insert(shown.end(), l.tied.begin(), l.tied.end());
  const bool categories = !l.x_numeric;  // text x, or none: drawn at its places, labelled
  const fs::path dir = fs::path(out) / "headlines";
  fs::create_directories(dir);
  std::vector<std::string> written;
  for (const Headline& h : headlines()) {
    const std::vector<HeadlineGroup> groups = headline_groups(l, points, h.key);
    if (std::none_of(groups.begin(), groups.end(), [](const HeadlineGroup& g) { return !g.with_value.empty(); })) continue;
    const std::string name = h.key;
    {
      std::ofstream csv(dir / (name + ".csv"));
      csv << "series";
      for (std::size_t k : shown) csv << "," << text::csv_field(keys[k]);
      if (categories) csv << ",x_index";
      csv << ",points,n," << name << ".min," << name << ".median," << name << ".max,ids\n";
      for (const HeadlineGroup& g : groups) {
        const SweepPointSummary& first = points[g.points.front()];
        csv << g.series;
        for (std::size_t k : shown) csv << "," << text::csv_field(first.values[k]);
        if (categories) csv << "," << g.x_index;
        csv << "," << g.points.size() << "," << g.with_value.size();
        if (g.with_value.empty()) csv << ",,,";
        else csv << "," << digits(g.min) << "," << digits(g.median) << "," << digits(g.max);
        std::string ids;
        for (std::size_t i : g.with_value) ids += (ids.empty() ? "" : " ") + points[i].id;
        csv << "," << text::csv_field(ids) << "\n";
      }
    }
    written.push_back(name);
    if (!plots || !plot::gnuplot_available()) continue;

    // Columns (1-based) as written above.
    const std::size_t x_col = categories ? shown.size() + 2 : l.series.size() + 2;
    const std::size_t min_col = shown.size() + (categories ? 1 : 0) + 4;
    const std::string data = gp_quote("headlines/" + name + ".csv"), sc = "*" + digits(h.scale);
    std::string over;  // the replicate axes a group's min-max is over
    for (const std::string& k : keys)
      if (is_replicate_key(k)) over += (over.empty() ? ": median and min-max over " : " x ") + k;
    if (over.empty()) over = " (no seed or sample varied: one point a setting)";
    std::string x_label = l.has_x ? keys[l.x] : "all points";
    for (std::size_t k : l.tied) x_label += " (with " + keys[k] + ")";
    std::string body = "set key outside right\nset grid\nset xlabel " + gp_quote(x_label) + "\nset ylabel " +
                       gp_quote(std::string(h.label) + (std::string(h.unit) == "-" ? "" : " [" + std::string(h.unit) + "]")) +
                       "\nset title " + gp_quote(std::string(h.label) + over) + "\n";
    if (categories) {
      std::vector<std::string> ticks;
      for (const HeadlineGroup& g : groups) {
        if (static_cast<int>(ticks.size()) <= g.x_index) ticks.resize(g.x_index + 1);
        ticks[g.x_index] = l.has_x ? points[g.points.front()].values[l.x] : "all points";
      }
      body += "set xrange [-0.5:" + std::to_string(ticks.size()) + "-0.5]\nset xtics (";
      for (std::size_t i = 0; i < ticks.size(); ++i) body += (i ? ", " : "") + gp_quote(ticks[i]) + " " + std::to_string(i);
      body += ")\n";
    } else {
      double lo = 0, hi = 0;
      for (std::size_t i = 0; i < groups.size(); ++i) {
        const double x = number_or_zero(points[groups[i].points.front()].values[l.x]);
        lo = i ? std::min(lo, x) : x, hi = i ? std::max(hi, x) : x;
      }
      if (lo > 0 && hi >= 100 * lo) body += "set logscale x\n";  // e.g. strengths over decades
      body += "set offsets graph 0.03, graph 0.03, 0, 0\n";
    }
    std::string plot;
    const int n_series = groups.back().series;
    for (int s = 1; s <= n_series; ++s) {
      std::string title;
      for (std::size_t j = 0; j < l.series.size(); ++j) {
        const auto g = std::find_if(groups.begin(), groups.end(), [&](const HeadlineGroup& x) { return x.series == s; });
        title += (j ? ", " : "") + keys[l.series[j]] + " = " + points[g->points.front()].values[l.series[j]];
      }
      if (title.empty()) title = "median, min-max";
      // A series' rows only: the others' y is undefined, which gnuplot skips.
      const std::string only = "($1 == " + std::to_string(s) + " ? ";
      const auto col = [&](std::size_t c) { return "$" + std::to_string(c) + sc; };
      const std::string x = "($" + std::to_string(x_col) + ")", lo = only + col(min_col) + " : 1/0)",
                        med = only + col(min_col + 1) + " : 1/0)", hi = "(" + col(min_col + 2) + ")";
      const std::string ls = " lw 2 lc " + std::to_string(s), sep = plot.empty() ? "plot " : ", \\\n     ";
      if (!categories)  // the band between min and max, under the median's line
        plot += sep + data + " using " + x + ":" + lo + ":" + hi + " with filledcurves fs transparent solid 0.2 noborder" +
                ls + " notitle, \\\n     ";
      // categories get no line between them: a mode is no step on a scale
      plot += (categories ? sep : "") + data + " using " + x + ":" + med + ":" + lo + ":" + hi +
              (categories ? " with yerrorbars pt 7" : " with yerrorlines pt 7") +
              ls + " title " + gp_quote(title);
    }
    body += plot + "\n";
    fs::create_directories(fs::path(out) / "gnuplot");
    std::ofstream(fs::path(out) / "gnuplot" / ("headline_" + name + ".gp"))
        << plot::gnuplot_two_terminals("headlines/" + name, body);
    plot::run_gnuplot(out, "gnuplot/headline_" + name + ".gp", "gnuplot/headline_" + name + ".log");
  }
  return written;
}

}  // namespace dem::analysis
