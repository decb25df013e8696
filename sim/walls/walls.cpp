#include "walls/walls.h"

namespace dem {

std::vector<Wall> BoxWalls::make(double lx, double ly, double height, double kn, double ks,
                                 double friction, double platen_velocity) {
  auto wall = [&](std::string name, int axis, double side, double pos, double vel) {
    return Wall{std::move(name), axis, side, pos, vel, kn, ks, friction};
  };
  return {wall("x_low", 0, 1, 0, 0),      wall("x_high", 0, -1, lx, 0),
          wall("y_low", 1, 1, 0, 0),      wall("y_high", 1, -1, ly, 0),
          wall("bottom", 2, 1, 0, 0),     wall("top", 2, -1, height, -platen_velocity)};
}

}  // namespace dem
