// The browser viewer's data and files; see html_viewer.h. The layout of the buffers is written
// into the meta data beside them and read by web/src/viewer.js.
#include "html_viewer.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <unordered_map>

#include "analyze.h"
#include "replay_state.h"
#include "text_formats.h"

namespace dem::replay {
namespace {

static_assert(std::endian::native == std::endian::little, "the page reads the buffers as little-endian typed arrays");

// A frame index that no frame has: the particle never changes status / the event never shows.
constexpr std::uint16_t kNever = std::numeric_limits<std::uint16_t>::max();

template <class T>
std::string bytes_of(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

template <class T>
std::string array(const std::vector<T>& v) {
  std::string o = "[";
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) o += ',';
    o += num(static_cast<double>(v[i]));
  }
  return o + "]";
}

std::string base64(const std::string& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string o;
  o.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = static_cast<unsigned char>(in[i]) << 16 | static_cast<unsigned char>(in[i + 1]) << 8 |
                       static_cast<unsigned char>(in[i + 2]);
    o += t[v >> 18], o += t[v >> 12 & 63], o += t[v >> 6 & 63], o += t[v & 63];
  }
  if (i < in.size()) {
    unsigned v = static_cast<unsigned char>(in[i]) << 16;
    if (i + 1 < in.size()) v |= static_cast<unsigned char>(in[i + 1]) << 8;
    o += t[v >> 18], o += t[v >> 12 & 63];
    o += i + 1 < in.size() ? t[v >> 6 & 63] : '=';
    o += '=';
  }
  return o;
}

// Values stored as 16-bit codes: value = origin + step * code, code in [0, kMaxCode]; kNever
// (65535) is left free to mean "none". Over the 60 mm of the paper's box a step is 0.92 um, far
// below what a pixel shows, and the page is a quarter of the size Float32 would make it.
constexpr std::uint16_t kMaxCode = kNever - 1;
struct Quantiser {
  double origin = 0, step = 1;
  static Quantiser over(double lo, double hi) {
    if (!(lo <= hi)) return {};  // nothing to quantise
    return {lo, hi > lo ? (hi - lo) / kMaxCode : 1};
  }
  std::uint16_t code(double v) const {
    return static_cast<std::uint16_t>(std::clamp(std::lround((v - origin) / step), 0L, static_cast<long>(kMaxCode)));
  }
  std::string json() const { return "{\"origin\":" + num(origin) + ",\"step\":" + num(step) + "}"; }
};

// One particle over the whole run: its life in frames and what does not change while it lives.
struct Grain {
  std::int64_t id;
  std::uint16_t from, to, changed = kNever, status;
  double radius;
  double since;  // strain at which it became a fragment or softened; NaN: intact or unknown
};

}  // namespace

ViewerData viewer_data(const events::LogReader& log, const std::vector<Frame>& given) {
  Replayer replayer(log);
  const auto& snaps = replayer.snapshots();
  std::vector<Frame> frames{Frame{0, snaps.front().strain, snaps.front().step}};
  frames.insert(frames.end(), given.begin(), given.end());
  if (frames.size() >= kNever) throw std::invalid_argument("too many frames for the viewer");

  // When each fragment and softened grain got its status, for colouring by strain.
  std::unordered_map<std::int64_t, double> since;
  for (const events::Event& e : replayer.events())
    if (e.kind == events::EventKind::fragment_insert || e.kind == events::EventKind::stiffness_reduce)
      since[e.particle] = e.strain;

  // Grains are sent once with their life; a base snapshot adds only the positions of the grains
  // live in its frames, since positions are all that changes from one snapshot to the next.
  struct Point { double x, y, z; };
  struct Keyframe {
    std::int64_t step = 0;
    double strain = 0;
    std::uint16_t first_frame = 0, last_frame = 0;
    std::unordered_map<std::int64_t, Point> at;  // where each grain live in its frames stands
  };
  std::vector<Grain> grains;
  std::unordered_map<std::int64_t, std::size_t> grain_index;
  std::vector<Keyframe> keyframes;
  std::vector<std::uint16_t> frame_keyframe;
  std::vector<std::size_t> frame_live;
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  double r_max = 0, strain_lo = 0, strain_hi = 0;
  auto extend = [&](double x, double y, double z) {
    const double p[3] = {x, y, z};
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
  };
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const ReplayState& s = replayer.advance_to(frames[f].step);
    const auto fi = static_cast<std::uint16_t>(f);
    if (keyframes.empty() || keyframes.back().step != s.base_snapshot) {
      Keyframe k;
      k.step = s.base_snapshot;
      k.first_frame = fi;
      for (const auto& si : snaps)
        if (si.step == s.base_snapshot) k.strain = si.strain;
      k.at.reserve(s.particles.size() * 5 / 4);
      keyframes.push_back(std::move(k));
    }
    Keyframe& k = keyframes.back();
    k.last_frame = fi;
    for (const auto& [id, p] : s.particles) {
      if (k.at.try_emplace(id, Point{p.x, p.y, p.z}).second) extend(p.x, p.y, p.z);
      auto [it, inserted] = grain_index.try_emplace(id, grains.size());
      if (inserted) {
        auto sn = since.find(id);
        grains.push_back(Grain{id, fi, fi, kNever, static_cast<std::uint16_t>(p.status), p.radius,
                               sn != since.end() ? sn->second : std::numeric_limits<double>::quiet_NaN()});
        r_max = std::max(r_max, p.radius);
      }
      Grain& g = grains[it->second];
      if (g.to + 1u < f) throw std::logic_error("viewer: particle " + std::to_string(id) + " is live again after it left");
      g.to = fi;
      if (g.changed == kNever && static_cast<std::uint16_t>(p.status) != g.status) g.changed = fi;
    }
    frame_keyframe.push_back(static_cast<std::uint16_t>(keyframes.size() - 1));
    frame_live.push_back(s.particles.size());
  }

  std::vector<const events::Event*> shown_events;
  for (const events::Event& e : replayer.events())
    if (e.kind == events::EventKind::crush || e.kind == events::EventKind::bond_break) {
      shown_events.push_back(&e);
      extend(e.x, e.y, e.z);
      r_max = std::max(r_max, e.radius);
    }
  for (const events::Event& e : replayer.events()) strain_lo = std::min(strain_lo, e.strain), strain_hi = std::max(strain_hi, e.strain);
  const Quantiser qpos[3] = {Quantiser::over(lo[0], hi[0]), Quantiser::over(lo[1], hi[1]), Quantiser::over(lo[2], hi[2])};
  const Quantiser qradius = Quantiser::over(0, r_max), qstrain = Quantiser::over(strain_lo, strain_hi);

  ViewerData d;
  std::vector<std::uint16_t> grain_codes;
  grain_codes.reserve(6 * grains.size());
  for (const Grain& g : grains)
    grain_codes.insert(grain_codes.end(), {g.from, g.to, g.changed, g.status, qradius.code(g.radius),
                                           std::isnan(g.since) ? kNever : qstrain.code(g.since)});
  d.buffers.emplace_back("grains", bytes_of(grain_codes));
  d.grains = grains.size();

  std::ostringstream keyframes_json;
  for (std::size_t k = 0; k < keyframes.size(); ++k) {
    const Keyframe& kf = keyframes[k];
    std::vector<std::uint16_t> xyz;
    xyz.reserve(3 * kf.at.size());
    for (const Grain& g : grains) {
      if (g.from > kf.last_frame || g.to < kf.first_frame) continue;
      const Point& p = kf.at.at(g.id);
      xyz.insert(xyz.end(), {qpos[0].code(p.x), qpos[1].code(p.y), qpos[2].code(p.z)});
    }
    if (xyz.size() != 3 * kf.at.size()) throw std::logic_error("viewer: a snapshot's grains do not match their lives");
    d.buffers.emplace_back("kf" + std::to_string(k) + "_xyz", bytes_of(xyz));
    d.particle_records += kf.at.size();
    d.keyframes++;
    keyframes_json << (k ? "," : "") << "{\"step\":" << kf.step << ",\"strain\":" << num(kf.strain)
                   << ",\"particles\":" << kf.at.size() << "}";
  }

  // Events: where, how large, when, the first frame at or after their step, and their kind.
  std::vector<std::uint16_t> event_codes;
  std::vector<std::size_t> crushes_by_frame(frames.size(), 0), breaks_by_frame(frames.size(), 0);
  for (const events::Event* e : shown_events) {
    const bool crush = e->kind == events::EventKind::crush;
    (crush ? d.crushes : d.bond_breaks)++;
    auto it = std::lower_bound(frames.begin(), frames.end(), e->step,
                               [](const Frame& f, std::int64_t step) { return f.step < step; });
    const auto frame = it == frames.end() ? kNever : static_cast<std::uint16_t>(it - frames.begin());
    if (frame != kNever) (crush ? crushes_by_frame : breaks_by_frame)[frame]++;
    event_codes.insert(event_codes.end(),
                       {qpos[0].code(e->x), qpos[1].code(e->y), qpos[2].code(e->z), qradius.code(e->radius),
                        qstrain.code(e->strain), frame,
                        static_cast<std::uint16_t>(crush ? ViewerEventKind::crush : ViewerEventKind::bond_break)});
  }
  d.buffers.emplace_back("events", bytes_of(event_codes));
  for (std::size_t f = 1; f < frames.size(); ++f)
    crushes_by_frame[f] += crushes_by_frame[f - 1], breaks_by_frame[f] += breaks_by_frame[f - 1];

  std::vector<float> macro;
  for (const auto& m : log.macro()) macro.insert(macro.end(), {static_cast<float>(m.strain), static_cast<float>(m.stress_zz)});
  d.buffers.emplace_back("macro", bytes_of(macro));

  // dem-analyze's band with its default options, over all crushes.
  const analysis::Report report = analysis::analyze(log, analysis::AnalyzeOptions{});
  const analysis::Band& b = report.band;
  // The band shows from the first frame at its onset on; without an onset it is not shown at all
  // (a few scattered crushes make a "band" of one bin).
  long onset_frame = -1;
  if (b.found && b.onset_found) {
    onset_frame = static_cast<long>(frames.size()) - 1;
    while (onset_frame > 0 && frames[onset_frame - 1].strain >= b.onset_strain) --onset_frame;
  }

  std::vector<double> fs;
  std::vector<std::int64_t> steps;
  for (const Frame& f : frames) fs.push_back(f.strain), steps.push_back(f.step);
  std::vector<double> kstrain;
  for (auto k : frame_keyframe) kstrain.push_back(keyframes[k].strain);
  const double H0 = report.info.H0;
  std::ostringstream j;
  j << "{\"format\":2"
    << ",\"log\":" << text::json_string(std::filesystem::path(log.path()).filename().string())
    << ",\"status\":" << text::json_string(report.info.status)
    << ",\"program_version\":" << text::json_string(report.info.program_version)
    << ",\"crushing_mode\":" << text::json_string(report.info.crushing_mode)
    << ",\"effects\":" << text::json_string(report.info.effects)
    << ",\"box_x\":" << num(log.run_number(events::run_key::box_x).value_or(std::nan("")))
    << ",\"box_y\":" << num(log.run_number(events::run_key::box_y).value_or(std::nan("")))
    << ",\"H0\":" << num(H0) << ",\"mean_diameter\":" << num(report.info.mean_diameter)
    // The bottom platen's share of the strain (0.5 in a symmetric test), to draw it where it stands.
    << ",\"bottom_share\":" << num(report.info.bottom_share())
    << ",\"crushes\":" << d.crushes << ",\"bond_breaks\":" << d.bond_breaks
    << ",\"frames\":{\"strain\":" << array(fs) << ",\"step\":" << array(steps)
    << ",\"keyframe\":" << array(frame_keyframe) << ",\"live\":" << array(frame_live)
    << ",\"crushes\":" << array(crushes_by_frame) << ",\"bond_breaks\":" << array(breaks_by_frame) << "}"
    << ",\"keyframes\":[" << keyframes_json.str() << "]"
    << ",\"quantum\":{\"x\":" << qpos[0].json() << ",\"y\":" << qpos[1].json() << ",\"z\":" << qpos[2].json()
    << ",\"radius\":" << qradius.json() << ",\"strain\":" << qstrain.json() << "}"
    << ",\"band\":{\"found\":" << (b.found ? "true" : "false") << ",\"lo\":" << num(b.lo) << ",\"hi\":" << num(b.hi)
    << ",\"centre\":" << num(b.centre) << ",\"width\":" << num(b.width) << ",\"share\":" << num(b.share)
    << ",\"onset_found\":" << (b.onset_found ? "true" : "false") << ",\"onset_strain\":" << num(b.onset_strain)
    << ",\"frame\":" << onset_frame << "}"
    << ",\"buffers\":{";
  for (std::size_t i = 0; i < d.buffers.size(); ++i)
    j << (i ? "," : "") << text::json_string(d.buffers[i].first) << ":" << d.buffers[i].second.size();
  j << "}}";
  d.meta_json = j.str();
  return d;
}

std::vector<ViewerFile> viewer_files(const ViewerData& data, const std::string& assets_dir) {
  namespace fs = std::filesystem;
  std::vector<ViewerFile> files;
  for (const char* a : {"index.html", "viewer.js"}) {
    const fs::path path = fs::path(assets_dir) / a;
    std::ifstream in(path, std::ios::binary);
    if (!fs::is_regular_file(path) || !in)
      throw std::runtime_error("the viewer's page is missing (" + path.string() +
                               "): it is built with the project (target dem_web, needs node and npm: "
                               "scripts/install-deps)");
    files.push_back({a, std::string(std::istreambuf_iterator<char>(in), {})});
  }
  auto script = [&](const std::string& name, const std::string& head, const std::string& prefix, const std::string& tail) {
    std::string body = head;
    bool first = true;
    for (const auto& [n, bytes] : data.buffers)
      if (n.rfind(prefix, 0) == 0 && (!prefix.empty() || n.rfind("kf", 0) != 0)) {
        body += (first ? "" : ",\n") + text::json_string(n) + ": \"" + base64(bytes) + "\"";
        first = false;
      }
    files.push_back({name, body + tail});
  };
  // A script, not JSON, since pages opened from the file system may not fetch(); one per base
  // snapshot, which the page loads when it needs it, so that a large run shows its first frame
  // without waiting for all of them.
  script("data.js",
         "// dem-replay --html: the run for viewer.js; its snapshots' grains are in snapshot-K.js.\n"
         "window.DEM_RUN = {meta: " + data.meta_json + ",\nbuffers: {\n",
         "", "}};\n");
  for (std::size_t k = 0; k < data.keyframes; ++k)
    script("snapshot-" + std::to_string(k) + ".js", "DEM_RUN.add(" + std::to_string(k) + ", {\n",
           "kf" + std::to_string(k) + "_", "});\n");
  return files;
}

std::vector<std::string> write_html_viewer(const ViewerData& data, const std::string& assets_dir,
                                           const std::string& dir) {
  namespace fs = std::filesystem;
  const std::vector<ViewerFile> files = viewer_files(data, assets_dir);  // before DIR is made
  fs::create_directories(dir);
  std::vector<std::string> written;
  for (const ViewerFile& file : files) {
    const fs::path out = fs::path(dir) / file.name;
    std::ofstream f(out, std::ios::binary);
    f << file.body;
    if (!f.flush()) throw std::runtime_error("could not write " + out.string());
    written.push_back(file.name);
  }
  return written;
}

}  // namespace dem::replay
