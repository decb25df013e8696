#include <algorithm>
#include <filesystem>
#include <fstream>

#include "scene/scene.h"
#include "sweep/sweep.h"
#include "text_formats.h"

namespace dem {

namespace fs = std::filesystem;

namespace {

// manifest.csv is read a line at a time: a newline in a value is written as a space.
std::string manifest_field(const std::string& value) {
  std::string field = text::csv_field(value);
  std::ranges::replace(field, '\n', ' ');
  return field;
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
      if (text::file_text(scene) != p.scene_text)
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
    const auto f = text::csv_fields(line);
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
    for (const std::string& k : plan.keys) out << "," << manifest_field(k);
    out << ",status,reason\n";
    for (const SweepPoint& p : plan.points) {
      out << p.id;
      for (const std::string& v : p.values) out << "," << manifest_field(v);
      const auto it = states.find(p.id);
      const PointState s = it == states.end() ? PointState{} : it->second;
      out << "," << s.status << "," << manifest_field(s.reason) << "\n";
    }
  }
  fs::rename(tmp, path);
}

}  // namespace dem
