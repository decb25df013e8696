#include <filesystem>
#include <fstream>
#include <sstream>

#include "scene/scene.h"
#include "sweep/sweep.h"

namespace dem {

namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string csv(const std::string& v) {
  if (v.find_first_of(",\"\n") == std::string::npos) return v;
  std::string q = "\"";
  for (char c : v) q += c == '"' ? std::string("\"\"") : std::string(1, c == '\n' ? ' ' : c);
  return q + "\"";
}

std::vector<std::string> csv_fields(const std::string& line) {
  std::vector<std::string> f(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') f.back() += '"', ++i;
      else if (c == '"') quoted = false;
      else f.back() += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      f.emplace_back();
    } else {
      f.back() += c;
    }
  }
  return f;
}

}  // namespace

std::string point_dir(const std::string& dir, const SweepPoint& p) { return (fs::path(dir) / "points" / p.id).string(); }

void write_points(const SweepPlan& plan, const std::string& dir) {
  const fs::path points = fs::path(dir) / "points";
  std::error_code ec;
  if (fs::exists(points, ec)) {
    for (const auto& e : fs::directory_iterator(points)) {
      bool ours = false;
      for (const SweepPoint& p : plan.points) ours = ours || e.path().filename() == p.id;
      if (!ours && e.is_directory())
        throw SceneError(dir + " holds another sweep (its point " + e.path().filename().string() + " is not one of " +
                         plan.path + "'s); choose another --out");
    }
  }
  for (const SweepPoint& p : plan.points) {
    const fs::path pd = point_dir(dir, p), scene = pd / "scene.toml";
    if (fs::exists(scene, ec)) {
      if (slurp(scene) != p.scene_text)
        throw SceneError(dir + " holds another sweep (" + scene.string() + " is not the scene " + plan.path +
                         " gives this point now); choose another --out");
      continue;
    }
    fs::create_directories(pd);
    const fs::path tmp = pd / "scene.toml.tmp";
    std::ofstream(tmp) << p.scene_text;
    fs::rename(tmp, scene);
  }
  fs::copy_file(plan.path, fs::path(dir) / "sweep.toml", fs::copy_options::overwrite_existing, ec);
}

std::vector<std::string> point_command(const SweepOptions& o, const SweepPoint& p, bool force) {
  const std::string pd = point_dir(o.out, p);
  return {"run", pd + "/scene.toml", "--out", pd + "/run.db", force ? "--force" : "--continue",
          "--threads", std::to_string(o.threads_per_run), "--progress", "5"};
}

std::map<std::string, PointState> read_manifest(const std::string& dir) {
  std::map<std::string, PointState> states;
  std::ifstream in(fs::path(dir) / "manifest.csv");
  std::string line;
  if (!std::getline(in, line)) return states;
  while (std::getline(in, line)) {
    const auto f = csv_fields(line);
    if (f.size() < 3) continue;
    states[f[0]] = {f[f.size() - 2], f[f.size() - 1]};
  }
  return states;
}

void write_manifest(const SweepPlan& plan, const std::string& dir, const std::map<std::string, PointState>& states) {
  const fs::path path = fs::path(dir) / "manifest.csv", tmp = fs::path(dir) / "manifest.csv.tmp";
  {
    std::ofstream out(tmp);
    out << "id";
    for (const std::string& k : plan.keys) out << "," << csv(k);
    out << ",status,reason\n";
    for (const SweepPoint& p : plan.points) {
      out << p.id;
      for (const std::string& v : p.values) out << "," << csv(v);
      const auto it = states.find(p.id);
      const PointState s = it == states.end() ? PointState{} : it->second;
      out << "," << s.status << "," << csv(s.reason) << "\n";
    }
  }
  fs::rename(tmp, path);
}

}  // namespace dem
