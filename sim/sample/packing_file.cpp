#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "sample/packing.h"

namespace dem {

Packing read_packing_file(const std::string& path, double box_x, double box_y) {
  std::ifstream in(path);
  if (!in) throw SceneError(path + ": cannot open the packing file");
  Packing pk;
  std::string line;
  int line_no = 0;
  auto fail = [&](const std::string& what) {
    throw SceneError(path + ":" + std::to_string(line_no) + ": " + what);
  };
  while (std::getline(in, line)) {
    ++line_no;
    std::istringstream s(line);
    std::string first;
    if (!(s >> first)) continue;
    if (first[0] == '#') {
      std::string word;
      if (first == "#" && (s >> word) && word == "H0") {
        if (!(s >> pk.height) || !(pk.height > 0)) fail("expected '# H0 <height in m>'");
      }
      continue;
    }
    double x, y, z, r;
    std::istringstream row(line);
    std::string rest;
    if (!(row >> x >> y >> z >> r) || (row >> rest))
      fail("expected four numbers 'x y z r' (metres)");
    if (!(r > 0)) fail("radius must be > 0");
    if (!(std::isfinite(x) && std::isfinite(y) && std::isfinite(z))) fail("position must be finite");
    pk.centre.emplace_back(x, y, z);
    pk.radius.push_back(r);
  }
  if (pk.centre.empty()) throw SceneError(path + ": no particles in the packing file");
  if (!(pk.height > 0)) throw SceneError(path + ": missing the '# H0 <m>' line (top platen height)");
  for (std::size_t q = 0; q < pk.centre.size(); ++q) {
    const Vec3& c = pk.centre[q];
    if (c[0] < 0 || c[0] > box_x || c[1] < 0 || c[1] > box_y || c[2] < 0 || c[2] > pk.height)
      throw SceneError(path + ": particle " + std::to_string(q) + " lies outside the box " +
                       std::to_string(box_x) + " x " + std::to_string(box_y) + " x H0");
  }
  return pk;
}

void write_packing_file(const std::string& path, const Packing& pk) {
  std::ofstream out(path);
  if (!out) throw SceneError(path + ": cannot write the packing file");
  out << std::setprecision(17) << "# H0 " << pk.height << "\n# x y z r  (m)\n";
  for (std::size_t q = 0; q < pk.centre.size(); ++q)
    out << pk.centre[q][0] << ' ' << pk.centre[q][1] << ' ' << pk.centre[q][2] << ' '
        << pk.radius[q] << '\n';
}

}  // namespace dem
