# sim/: the solver library (dem_sim) and the dem-sim command. Depends on events/, Eigen.
add_library(dem_sim STATIC
  core/particles.cpp
  core/simulation.cpp
  core/simulation_state.cpp
  neighbour/verlet_builder.cpp
  walls/walls.cpp
  bonds/parallel_bonds.cpp
  integrate/time_step.cpp
  measure/measurements.cpp
  crushing/crushing.cpp
  crushing/fragments.cpp
  sample/packing_file.cpp
  sample/radius_growth.cpp
  scene/toml_reader.cpp
  scene/scene_loader.cpp
  run/runner.cpp
)
target_include_directories(dem_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dem_sim PUBLIC dem_events Eigen3::Eigen OpenMP::OpenMP_CXX tomlplusplus::tomlplusplus)
set(DEM_MARCH "x86-64-v2" CACHE STRING "Target CPU for the solver (-march); x86-64-v2 runs on any x86-64 machine of the last 15 years")
target_compile_options(dem_sim PUBLIC -march=${DEM_MARCH})

add_executable(dem-sim main.cpp)
target_link_libraries(dem-sim PRIVATE dem_sim CLI11::CLI11)
