// The one dispatch from a scene's [sample] to the packing it runs on (sample/packing.h).
#include <algorithm>
#include <cmath>

#include "core/number_text.h"
#include "core/sphere.h"
#include "sample/packing.h"

namespace dem {

namespace {

// [[materials]] fraction: the generators make every grain with [material]'s properties (a
// packing is geometry); then each material gets round(fraction x count) grains (cumulative
// rounding, so the counts add up), chosen at random whatever their size, from a stream of its
// own: a scene without fractions draws nothing and makes the sample it always made.
std::string assign_materials(Packing& pk, const Scene& scene) {
  const auto& fractions = scene.sample.material_fraction;
  if (fractions.empty()) return "";
  const std::size_t n = pk.radius.size();
  std::vector<std::size_t> order(n);
  for (std::size_t q = 0; q < n; ++q) order[q] = q;
  Random rng(Random(scene.seed ^ 0x6d6174657269616cull).next());  // "material"
  for (std::size_t q = n; q > 1; --q) std::swap(order[q - 1], order[rng.next() % q]);  // Fisher-Yates
  pk.material.assign(n, 0);
  double cumulative = 0;
  std::size_t given = 0;
  std::string said;
  for (const auto& [id, f] : fractions) {
    cumulative += f;
    const std::size_t until = std::min(n, static_cast<std::size_t>(std::llround(cumulative * static_cast<double>(n))));
    for (std::size_t k = given; k < until; ++k) pk.material[order[k]] = id;
    said += ", material " + std::to_string(id) + " " + std::to_string(until - given) + " grains";
    given = std::max(given, until);
  }
  return "material 0 " + std::to_string(n - given) + " grains" + said;
}

}  // namespace

MadeSample make_scene_sample(const Scene& scene, const std::function<void(const PluviationInfo&)>& progress) {
  const SampleSettings& s = scene.sample;
  MadeSample made;
  if (s.generator == "file") {
    try {
      made.packing = read_packing_file(s.file, s.box_x, s.box_y, packing_materials(scene));
    } catch (const SceneError& e) {
      throw SceneError(scene.path + ": sample.file: " + e.what());
    }
    made.origin = "packing file " + s.file;
  } else if (s.generator == "pluviation") {
    made.packing = pluviate_packing(scene, &made.pluviation, progress);
    made.origin = "pluviation of " + std::to_string(s.count) + " grains from a " +
                  exact_text(made.pluviation.column_height) + " m column, at rest after " +
                  exact_text(made.pluviation.time) + " s (seed " + std::to_string(scene.seed) + ")";
  } else {
    made.packing = grow_packing(scene);
    double solid = 0;
    for (double r : made.packing.radius) solid += sphere_volume(r);
    const double porosity = 1 - solid / (s.box_x * s.box_y * made.packing.height);
    made.origin = "radius growth of " + std::to_string(s.count) + " grains to porosity " + short_text(s.porosity) +
                  ", seated below " + short_text(s.seating_stress) + " Pa at porosity " + short_text(porosity) +
                  " (seed " + std::to_string(scene.seed) + ")";
  }
  if (s.generator != "file") made.materials = assign_materials(made.packing, scene);
  if (!made.materials.empty()) made.origin += "; [[materials]] fractions: " + made.materials;
  return made;
}

}  // namespace dem
