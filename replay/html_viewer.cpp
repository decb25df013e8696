// The browser viewer's data and files; see html_viewer.h. The layout of the buffers is written
// into the meta data beside them and read by web/src/viewer.js.
#include "html_viewer.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <unordered_map>

#include "analyze.h"
#include "replay_state.h"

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

std::string quoted(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\', o += c;
    else if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
    } else o += c;
  }
  return o + "\"";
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

double run_number(const events::LogReader& log, const std::string& key) {
  auto v = log.run_value(key);
  if (!v) return std::nan("");
  try {
    return std::stod(*v);
  } catch (const std::exception&) {
    return std::nan("");
  }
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

// One particle as live in the frames of one base snapshot.
struct Record {
  float x, y, z, r;
  std::uint16_t from, to, changed = kNever, status;
  float since;  // strain at which it became a fragment or softened; NaN: intact or unknown
};

}  // namespace

ViewerData viewer_data(const events::LogReader& log, const std::vector<Frame>& given) {
  Replayer replayer(log);
  const auto& snaps = replayer.snapshots();
  std::vector<Frame> frames{Frame{0, snaps.front().strain, snaps.front().step}};
  frames.insert(frames.end(), given.begin(), given.end());
  if (frames.size() >= kNever) throw std::invalid_argument("too many frames for the viewer");

  // When each fragment and softened grain got its status, for colouring by strain.
  std::unordered_map<std::int64_t, float> since;
  for (const events::Event& e : replayer.events())
    if (e.kind == events::EventKind::fragment_insert || e.kind == events::EventKind::stiffness_reduce)
      since[e.particle] = static_cast<float>(e.strain);

  struct Keyframe {
    std::int64_t step = 0;
    double strain = 0;
    std::vector<Record> records;
    std::unordered_map<std::int64_t, std::size_t> index;
  };
  std::vector<Keyframe> keyframes;
  std::vector<std::uint16_t> frame_keyframe;
  std::vector<std::size_t> frame_live;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const ReplayState& s = replayer.advance_to(frames[f].step);
    if (keyframes.empty() || keyframes.back().step != s.base_snapshot) {
      Keyframe k;
      k.step = s.base_snapshot;
      for (const auto& si : snaps)
        if (si.step == s.base_snapshot) k.strain = si.strain;
      k.index.reserve(s.particles.size() * 5 / 4);
      keyframes.push_back(std::move(k));
    }
    Keyframe& k = keyframes.back();
    const auto fi = static_cast<std::uint16_t>(f);
    for (const auto& [id, p] : s.particles) {
      auto [it, inserted] = k.index.try_emplace(id, k.records.size());
      if (inserted) {
        auto sn = since.find(id);
        k.records.push_back(Record{static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z),
                                   static_cast<float>(p.radius), fi, fi, kNever,
                                   static_cast<std::uint16_t>(p.status),
                                   sn != since.end() ? sn->second : std::numeric_limits<float>::quiet_NaN()});
      }
      Record& r = k.records[it->second];
      r.to = fi;
      if (r.changed == kNever && static_cast<std::uint16_t>(p.status) != r.status) r.changed = fi;
    }
    frame_keyframe.push_back(static_cast<std::uint16_t>(keyframes.size() - 1));
    frame_live.push_back(s.particles.size());
  }

  ViewerData d;
  std::ostringstream keyframes_json;
  for (std::size_t k = 0; k < keyframes.size(); ++k) {
    const auto& recs = keyframes[k].records;
    std::vector<float> pos, sinces;
    std::vector<std::uint16_t> life;
    pos.reserve(4 * recs.size()), life.reserve(4 * recs.size()), sinces.reserve(recs.size());
    for (const Record& r : recs) {
      pos.insert(pos.end(), {r.x, r.y, r.z, r.r});
      life.insert(life.end(), {r.from, r.to, r.changed, r.status});
      sinces.push_back(r.since);
    }
    const std::string p = "kf" + std::to_string(k) + "_";
    d.buffers.emplace_back(p + "pos", bytes_of(pos));
    d.buffers.emplace_back(p + "life", bytes_of(life));
    d.buffers.emplace_back(p + "since", bytes_of(sinces));
    d.particle_records += recs.size();
    d.keyframes++;
    keyframes_json << (k ? "," : "") << "{\"step\":" << keyframes[k].step << ",\"strain\":" << num(keyframes[k].strain)
                   << ",\"particles\":" << recs.size() << "}";
  }

  // Events: where, how large, when, and the first frame at or after their step.
  std::vector<float> ev_pos;
  std::vector<std::uint16_t> ev_info;
  std::vector<std::size_t> crushes_by_frame(frames.size(), 0), breaks_by_frame(frames.size(), 0);
  for (const events::Event& e : replayer.events()) {
    if (e.kind != events::EventKind::crush && e.kind != events::EventKind::bond_break) continue;
    const bool crush = e.kind == events::EventKind::crush;
    (crush ? d.crushes : d.bond_breaks)++;
    auto it = std::lower_bound(frames.begin(), frames.end(), e.step,
                               [](const Frame& f, std::int64_t step) { return f.step < step; });
    const auto frame = it == frames.end() ? kNever : static_cast<std::uint16_t>(it - frames.begin());
    if (frame != kNever) (crush ? crushes_by_frame : breaks_by_frame)[frame]++;
    ev_pos.insert(ev_pos.end(), {static_cast<float>(e.x), static_cast<float>(e.y), static_cast<float>(e.z),
                                 static_cast<float>(e.radius), static_cast<float>(e.strain)});
    ev_info.insert(ev_info.end(),
                   {frame, static_cast<std::uint16_t>(crush ? ViewerEventKind::crush : ViewerEventKind::bond_break)});
  }
  d.buffers.emplace_back("ev_pos", bytes_of(ev_pos));
  d.buffers.emplace_back("ev_info", bytes_of(ev_info));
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
  j << "{\"format\":1"
    << ",\"log\":" << quoted(std::filesystem::path(log.path()).filename().string())
    << ",\"status\":" << quoted(report.info.status)
    << ",\"program_version\":" << quoted(report.info.program_version)
    << ",\"crushing_mode\":" << quoted(report.info.crushing_mode)
    << ",\"effects\":" << quoted(report.info.effects)
    << ",\"box_x\":" << num(run_number(log, "box_x")) << ",\"box_y\":" << num(run_number(log, "box_y"))
    << ",\"H0\":" << num(H0) << ",\"mean_diameter\":" << num(report.info.mean_diameter)
    << ",\"crushes\":" << d.crushes << ",\"bond_breaks\":" << d.bond_breaks
    << ",\"frames\":{\"strain\":" << array(fs) << ",\"step\":" << array(steps)
    << ",\"keyframe\":" << array(frame_keyframe) << ",\"live\":" << array(frame_live)
    << ",\"crushes\":" << array(crushes_by_frame) << ",\"bond_breaks\":" << array(breaks_by_frame) << "}"
    << ",\"keyframes\":[" << keyframes_json.str() << "]"
    << ",\"band\":{\"found\":" << (b.found ? "true" : "false") << ",\"lo\":" << num(b.lo) << ",\"hi\":" << num(b.hi)
    << ",\"centre\":" << num(b.centre) << ",\"width\":" << num(b.width) << ",\"share\":" << num(b.share)
    << ",\"onset_found\":" << (b.onset_found ? "true" : "false") << ",\"onset_strain\":" << num(b.onset_strain)
    << ",\"frame\":" << onset_frame << "}"
    << ",\"buffers\":{";
  for (std::size_t i = 0; i < d.buffers.size(); ++i)
    j << (i ? "," : "") << quoted(d.buffers[i].first) << ":" << d.buffers[i].second.size();
  j << "}}";
  d.meta_json = j.str();
  return d;
}

std::vector<std::string> write_html_viewer(const ViewerData& data, const std::string& assets_dir,
                                           const std::string& dir) {
  namespace fs = std::filesystem;
  const std::vector<std::string> assets{"index.html", "viewer.js"};
  for (const auto& a : assets)
    if (!fs::is_regular_file(fs::path(assets_dir) / a))
      throw std::runtime_error("the viewer's page is missing (" + (fs::path(assets_dir) / a).string() +
                               "): it is built with the project (target dem_web, needs node and npm: "
                               "scripts/install-deps)");
  fs::create_directories(dir);
  std::vector<std::string> written;
  for (const auto& a : assets) {
    fs::copy_file(fs::path(assets_dir) / a, fs::path(dir) / a, fs::copy_options::overwrite_existing);
    written.push_back(a);
  }
  auto write = [&](const std::string& name, const std::string& head, const std::string& prefix, const std::string& tail) {
    const fs::path out = fs::path(dir) / name;
    std::ofstream f(out, std::ios::binary);
    f << head;
    bool first = true;
    for (const auto& [n, bytes] : data.buffers)
      if (n.rfind(prefix, 0) == 0 && (!prefix.empty() || n.rfind("kf", 0) != 0)) {
        f << (first ? "" : ",\n") << quoted(n) << ": \"" << base64(bytes) << "\"";
        first = false;
      }
    f << tail;
    if (!f.flush()) throw std::runtime_error("could not write " + out.string());
    written.push_back(name);
  };
  // A script, not JSON, since pages opened from the file system may not fetch(); one per base
  // snapshot, which the page loads when it needs it, so that a large run shows its first frame
  // without waiting for all of them.
  write("data.js",
        "// dem-replay --html: the run for viewer.js; its snapshots' grains are in snapshot-K.js.\n"
        "window.DEM_RUN = {meta: " + data.meta_json + ",\nbuffers: {\n",
        "", "}};\n");
  for (std::size_t k = 0; k < data.keyframes; ++k)
    write("snapshot-" + std::to_string(k) + ".js", "DEM_RUN.add(" + std::to_string(k) + ", {\n",
          "kf" + std::to_string(k) + "_", "});\n");
  return written;
}

}  // namespace dem::replay
