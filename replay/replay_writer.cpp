// Writes the replay's files; see replay_writer.h. VTK files are ASCII XML (readable, diffable,
// and ParaView reads them directly); PNG and GIF come from one gnuplot script each.
#include "replay_writer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "gnuplot.h"

namespace dem::replay {
namespace {

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

void write_file(const std::filesystem::path& p, const std::string& text) {
  std::filesystem::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw std::runtime_error(p.string() + ": cannot write");
}

std::string frame_name(const std::string& stem, int frame, const std::string& ext) {
  char b[64];
  std::snprintf(b, sizeof b, "%s_%04d%s", stem.c_str(), frame, ext.c_str());
  return b;
}

template <class F>
void data_array(std::ostringstream& o, const char* type, const char* name, std::size_t n, F value, int comps = 1) {
  o << "<DataArray type=\"" << type << "\"";
  if (*name) o << " Name=\"" << name << "\"";
  if (comps > 1) o << " NumberOfComponents=\"" << comps << "\"";
  o << " format=\"ascii\">\n";
  for (std::size_t i = 0; i < n; ++i) o << value(i) << '\n';
  o << "</DataArray>\n";
}

// Ends the point data and writes the n points, each its own vertex (what ParaView draws).
template <class F>
void points_as_verts(std::ostringstream& o, std::size_t n, F xyz) {
  o << "</PointData>\n<Points>\n";
  data_array(o, "Float64", "", n, xyz, 3);
  o << "</Points>\n<Verts>\n";
  data_array(o, "Int64", "connectivity", n, [](std::size_t i) { return std::to_string(i); });
  data_array(o, "Int64", "offsets", n, [](std::size_t i) { return std::to_string(i + 1); });
  o << "</Verts>\n";
}

}  // namespace

std::string particles_vtp(const ReplayState& s, const std::string& origin, const ExtraPointData& extra) {
  std::vector<const ParticleState*> p;
  p.reserve(s.particles.size());
  std::unordered_map<std::int64_t, std::size_t> index;
  for (const auto& [id, ps] : s.particles) index[id] = p.size(), p.push_back(&ps);
  std::vector<std::pair<std::size_t, std::size_t>> lines;
  for (const auto& b : s.bonds) {
    auto ia = index.find(b.first), ib = index.find(b.second);
    if (ia != index.end() && ib != index.end()) lines.emplace_back(ia->second, ib->second);
  }
  const std::size_t n = p.size(), nl = lines.size();
  std::ostringstream o;
  o << "<?xml version=\"1.0\"?>\n<!-- " << origin << ": live particles at step " << s.step
    << "; status 0 intact, 1 fragment, 2 softened; lines are live bonds -->\n"
    << "<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n<PolyData>\n"
    << "<Piece NumberOfPoints=\"" << n << "\" NumberOfVerts=\"" << n << "\" NumberOfLines=\"" << nl
    << "\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n<PointData Scalars=\"radius\">\n";
  data_array(o, "Float64", "radius", n, [&](std::size_t i) { return num(p[i]->radius); });
  data_array(o, "Int32", "status", n, [&](std::size_t i) { return std::to_string(int(p[i]->status)); });
  data_array(o, "Int64", "id", n, [&](std::size_t i) { return std::to_string(p[i]->id); });
  data_array(o, "Int32", "crushed", n, [&](std::size_t i) { return std::to_string(int(p[i]->crushed)); });
  if (extra.material)
    data_array(o, "Int32", "material", n, [&](std::size_t i) {
      const auto m = extra.material->find(p[i]->id);
      return std::to_string(m == extra.material->end() ? 0 : m->second);
    });
  auto vectors = [&](const char* name, const std::map<std::int64_t, std::array<double, 3>>& by_id) {
    data_array(o, "Float64", name, n, [&](std::size_t i) {
      const std::array<double, 3>& v = by_id.at(p[i]->id);
      return num(v[0]) + " " + num(v[1]) + " " + num(v[2]);
    }, 3);
  };
  if (extra.velocity) vectors("velocity", *extra.velocity);
  if (extra.spin) vectors("spin", *extra.spin);
  points_as_verts(o, n, [&](std::size_t i) { return num(p[i]->x) + " " + num(p[i]->y) + " " + num(p[i]->z); });
  o << "<Lines>\n";
  data_array(o, "Int64", "connectivity", nl, [&](std::size_t i) { return std::to_string(lines[i].first) + " " + std::to_string(lines[i].second); });
  data_array(o, "Int64", "offsets", nl, [](std::size_t i) { return std::to_string(2 * (i + 1)); });
  o << "</Lines>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  return o.str();
}

std::string crushes_vtp(const std::vector<CrushMark>& all, int frame) {
  std::vector<const CrushMark*> c;
  for (const auto& m : all)
    if (m.frame <= frame) c.push_back(&m);
  const std::size_t n = c.size();
  std::ostringstream o;
  o << "<?xml version=\"1.0\"?>\n<!-- dem-replay: crush points up to frame " << frame
    << "; is_new = 1 for the crushes of this frame -->\n"
    << "<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n<PolyData>\n"
    << "<Piece NumberOfPoints=\"" << n << "\" NumberOfVerts=\"" << n
    << "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n<PointData Scalars=\"strain\">\n";
  data_array(o, "Float64", "strain", n, [&](std::size_t i) { return num(c[i]->strain); });
  data_array(o, "Float64", "radius", n, [&](std::size_t i) { return num(c[i]->radius); });
  data_array(o, "Int64", "id", n, [&](std::size_t i) { return std::to_string(c[i]->particle); });
  data_array(o, "Int64", "step", n, [&](std::size_t i) { return std::to_string(c[i]->step); });
  data_array(o, "Int32", "is_new", n, [&](std::size_t i) { return std::to_string(int(c[i]->frame == frame)); });
  points_as_verts(o, n, [&](std::size_t i) { return num(c[i]->x) + " " + num(c[i]->y) + " " + num(c[i]->z); });
  o << "</Piece>\n</PolyData>\n</VTKFile>\n";
  return o.str();
}

ReplayFiles write_replay(const events::LogReader& log, const std::vector<Frame>& frames,
                         const std::string& dir, const ReplayOutputOptions& opt) {
  namespace fs = std::filesystem;
  ReplayFiles out;
  const fs::path root(dir);
  Replayer rep(log);

  // Crush marks, each tagged with the first frame that shows it.
  std::vector<CrushMark> marks;
  for (const auto& e : rep.events()) {
    if (e.kind != events::EventKind::crush) continue;
    int frame = 0;
    for (const auto& f : frames)
      if (e.step <= f.step) { frame = f.index; break; }
    if (frame == 0) continue;  // after the last frame
    marks.push_back(CrushMark{e.x, e.y, e.z, e.radius, e.strain, e.step, e.particle, frame});
  }

  double box_x = opt.box_x, box_y = opt.box_y, H0 = opt.H0;
  {
    const ReplayState& s0 = rep.state();
    for (const auto& [id, p] : s0.particles) {
      if (opt.box_x <= 0) box_x = std::max(box_x, p.x + p.radius);
      if (opt.box_y <= 0) box_y = std::max(box_y, p.y + p.radius);
      if (opt.H0 <= 0) H0 = std::max(H0, p.z + p.radius);
    }
  }

  std::ostringstream pvd_p, pvd_c;
  const char* pvd_head = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n";
  pvd_p << pvd_head;
  pvd_c << pvd_head;
  for (const Frame& f : frames) {
    const ReplayState& s = rep.advance_to(f.step);
    FrameSummary fs_;
    fs_.frame = f;
    fs_.live = s.particles.size();
    for (const auto& [id, p] : s.particles) {
      fs_.intact += p.status == events::ParticleStatus::intact;
      fs_.fragments += p.status == events::ParticleStatus::fragment;
      fs_.softened += p.status == events::ParticleStatus::softened;
    }
    fs_.bonds = s.bonds.size();
    fs_.positions_step = s.base_snapshot;
    for (const auto& snap : rep.snapshots())
      if (snap.step == s.base_snapshot) fs_.positions_strain = snap.strain;
    fs_.crushed_total = s.crushed_ids.size();
    for (const auto& m : marks) fs_.new_crushes += m.frame == f.index;
    out.frames.push_back(fs_);
    if (opt.vtk) {
      const std::string pn = "vtk/" + frame_name("particles", f.index, ".vtp");
      const std::string cn = "vtk/" + frame_name("crushes", f.index, ".vtp");
      write_file(root / pn, particles_vtp(s));
      write_file(root / cn, crushes_vtp(marks, f.index));
      out.files.push_back(pn);
      out.files.push_back(cn);
      pvd_p << "<DataSet timestep=\"" << num(f.strain) << "\" group=\"\" part=\"0\" file=\"" << pn << "\"/>\n";
      pvd_c << "<DataSet timestep=\"" << num(f.strain) << "\" group=\"\" part=\"0\" file=\"" << cn << "\"/>\n";
    }
  }
  if (opt.vtk) {
    pvd_p << "</Collection>\n</VTKFile>\n";
    pvd_c << "</Collection>\n</VTKFile>\n";
    write_file(root / "particles.pvd", pvd_p.str());
    write_file(root / "crushes.pvd", pvd_c.str());
    out.files.push_back("particles.pvd");
    out.files.push_back("crushes.pvd");
  }

  {
    std::ostringstream c;
    c << "frame,step,strain,live_particles,intact,fragments,softened,bonds,crushed_total,new_crushes,"
         "positions_step,positions_strain\n";
    for (const auto& f : out.frames)
      c << f.frame.index << ',' << f.frame.step << ',' << num(f.frame.strain) << ',' << f.live << ','
        << f.intact << ',' << f.fragments << ',' << f.softened << ',' << f.bonds << ',' << f.crushed_total
        << ',' << f.new_crushes << ',' << f.positions_step << ',' << num(f.positions_strain) << '\n';
    write_file(root / "frames.csv", c.str());
    out.files.push_back("frames.csv");
    std::ostringstream m;
    m << "frame,step,strain,particle,x_m,y_m,z_m,radius_m\n";
    for (const auto& k : marks)
      m << k.frame << ',' << k.step << ',' << num(k.strain) << ',' << k.particle << ',' << num(k.x) << ','
        << num(k.y) << ',' << num(k.z) << ',' << num(k.radius) << '\n';
    write_file(root / "crush_frames.csv", m.str());
    out.files.push_back("crush_frames.csv");
  }

  if (!(opt.png || opt.gif) || frames.empty()) return out;
  if (!plot::gnuplot_available()) {
    out.notes.push_back("gnuplot not found: wrote VTK and CSV but no PNG frames or GIF "
                        "(install gnuplot-nox, see scripts/install-deps)");
    return out;
  }
  // One body draws frame k; PNG and GIF scripts loop over it.
  const int n = static_cast<int>(frames.size());
  std::ostringstream arrays;
  arrays << "array S[" << n << "]\narray NEW[" << n << "]\narray ALL[" << n << "]\narray POS[" << n << "]\n";
  for (int i = 0; i < n; ++i) {
    const FrameSummary& f = out.frames[static_cast<std::size_t>(i)];
    // POS: what the frame says about its positions when they are an earlier step's.
    const std::string pos = f.positions_earlier() ? "\\nparticle positions (ParaView files) from step " +
                                                        std::to_string(f.positions_step) + ", strain " +
                                                        num(f.positions_strain) + ": no snapshot at this strain"
                                                  : "";
    arrays << "S[" << i + 1 << "] = " << num(f.frame.strain) << "; NEW[" << i + 1 << "] = " << f.new_crushes
           << "; ALL[" << i + 1 << "] = " << f.crushed_total << "; POS[" << i + 1 << "] = \"" << pos << "\"\n";
  }
  const std::string X = num(box_x * 1e3), Y = num(box_y * 1e3), Z = num(H0 * 1e3), h0 = num(H0 * 1e3);
  // The platens where they stand at the frame's strain. Crushes are drawn at their absolute z,
  // so a bottom platen that moves (a symmetric test) is drawn rising from 0.
  std::string side_view, platens;
  if (opt.bottom_share > 0) {
    const std::string rise = h0 + "*" + num(opt.bottom_share) + "*S[k]";
    side_view = "  set title 'x-z side view (dashed: platens)'\n  set yrange [0:" + Z +
                "]\n  set ylabel 'z above the bottom platen at the start [mm]'\n";
    platens = "       " + h0 + "*(1-S[k]) + " + rise + " w l dt 2 lc rgb 'black' notitle, \\\n       " + rise +
              " w l dt 2 lc rgb 'black' notitle\n";
  } else {
    side_view = "  set title 'x-z side view (dashed: top platen)'\n  set yrange [0:" + Z +
                "]\n  set ylabel 'z above the bottom platen [mm]'\n";
    platens = "       " + h0 + "*(1-S[k]) w l dt 2 lc rgb 'black' notitle\n";
  }
  std::ostringstream body;
  body << "  set multiplot layout 1,2 title sprintf('Band growth, frame %d of " << n
       << ": axial strain %.4f [-], %d new crushes (red), %d crushed so far (grey)%s', k, S[k], NEW[k], ALL[k], POS[k])\n"
       << "  set title 'x-y projection'\n  set size ratio -1\n  set xrange [0:" << X << "]\n  set yrange [0:" << Y << "]\n"
       << "  set xlabel 'x [mm]'\n  set ylabel 'y [mm]'\n"
       << "  plot 'crush_frames.csv' skip 1 u ($1 < k ? $5*1e3 : 1/0):($6*1e3) w p pt 7 ps 0.5 lc rgb '#aaaaaa' notitle, \\\n"
       << "       '' skip 1 u ($1 == k ? $5*1e3 : 1/0):($6*1e3) w p pt 7 ps 0.9 lc rgb '#d62728' notitle\n"
       << side_view
       << "  plot 'crush_frames.csv' skip 1 u ($1 < k ? $5*1e3 : 1/0):($7*1e3) w p pt 7 ps 0.5 lc rgb '#aaaaaa' notitle, \\\n"
       << "       '' skip 1 u ($1 == k ? $5*1e3 : 1/0):($7*1e3) w p pt 7 ps 0.9 lc rgb '#d62728' notitle, \\\n"
       << platens
       << "  unset multiplot\n";
  const std::string head = "# dem-replay frames; run from the output directory.\nset datafile separator ','\n" + arrays.str();
  if (opt.png) {
    std::string s = head + "set terminal pngcairo noenhanced size 1200,620 font 'Sans,11'\n"
                           "do for [k=1:" + std::to_string(n) + "] {\n  set output sprintf('frames/frame_%04d.png', k)\n" +
                    body.str() + "  unset output\n}\n";
    write_file(root / "gnuplot/frames.gp", s);
    fs::create_directories(root / "frames");
    out.files.push_back("gnuplot/frames.gp");
    bool ok = plot::run_gnuplot(dir, "gnuplot/frames.gp", "gnuplot/frames.log");
    for (const auto& f : frames) {
      const std::string name = "frames/" + frame_name("frame", f.index, ".png");
      std::error_code ec;
      if (ok && fs::file_size(root / name, ec) > 0 && !ec) out.files.push_back(name);
      else ok = false;
    }
    if (!ok) out.notes.push_back("gnuplot failed on gnuplot/frames.gp (see gnuplot/frames.log)");
  }
  if (opt.gif) {
    std::string s = head + "set terminal gif animate delay " + std::to_string(opt.gif_delay_cs) +
                    " loop 0 noenhanced size 1200,620\nset output 'band_growth.gif'\n"
                    "do for [k=1:" + std::to_string(n) + "] {\n" + body.str() + "}\nunset output\n";
    write_file(root / "gnuplot/band_growth_gif.gp", s);
    out.files.push_back("gnuplot/band_growth_gif.gp");
    std::error_code ec;
    if (plot::run_gnuplot(dir, "gnuplot/band_growth_gif.gp", "gnuplot/band_growth_gif.log") &&
        fs::file_size(root / "band_growth.gif", ec) > 0 && !ec)
      out.files.push_back("band_growth.gif");
    else
      out.notes.push_back("gnuplot failed on gnuplot/band_growth_gif.gp (see gnuplot/band_growth_gif.log)");
  }
  return out;
}

}  // namespace dem::replay
