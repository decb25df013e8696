// The report rooms' shared pieces; see report_parts.h.
#include "report_parts.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace dem::analysis::report {
namespace {

std::string format(const char* spec, double v, const char* not_finite) {
  if (!std::isfinite(v)) return not_finite;
  char b[32];
  std::snprintf(b, sizeof b, spec, v);
  return b;
}

}  // namespace

std::string num(double v) { return format("%.10g", v, "nan"); }
std::string lbl(double v) { return format("%.4g", v, "n/a"); }
std::string txt(double v) { return format("%.6g", v, "n/a"); }

void Folder::write(const std::string& name, const std::string& text) {
  std::filesystem::path p = std::filesystem::path(dir_) / name;
  std::filesystem::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw std::runtime_error(p.string() + ": cannot write");
  written.push_back(name);
}

std::array<NamedRadiusSet, 3> radius_sets(const CrushedRadii& c) {
  return {{{"before", c.before}, {"during", c.during}, {"after", c.after}}};
}

std::array<NamedHalfFront, 2> half_fronts(const Report& r) {
  return {{{"lower", "bottom", r.front_lower}, {"upper", "top", r.front_upper}}};
}

const char* direction(const Front& f) { return f.dz_dstrain >= 0 ? "up" : "down"; }

std::string split_label(const CrushedRadii& c, const AnalyzeOptions& opt) {
  return "stress drop " + std::to_string(c.drop) + (opt.drop > 0 ? "" : " (the instability: the first at least half the largest)");
}

double diameter_unit(const Report& r) { return r.info.mean_diameter > 0 ? r.info.mean_diameter : 1; }

}  // namespace dem::analysis::report
