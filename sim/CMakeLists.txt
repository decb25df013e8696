# sim/: the solver library (dem_sim) and the dem-sim command. Depends on events/, Eigen.
add_library(dem_sim STATIC
  core/particles.cpp
  core/simulation.cpp
  neighbour/verlet_builder.cpp
  walls/walls.cpp
  bonds/parallel_bonds.cpp
  integrate/time_step.cpp
  measure/measurements.cpp
  crushing/crushing.cpp
  crushing/fragments.cpp
  sample/packing_file.cpp
  sample/placement.cpp
  sample/radius_growth.cpp
  sample/pluviation.cpp
  sample/packing_stats.cpp
  scene/toml_reader.cpp
  scene/scene_loader.cpp
  run/runner.cpp
)
target_include_directories(dem_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dem_sim PUBLIC dem_events Eigen3::Eigen OpenMP::OpenMP_CXX tomlplusplus::tomlplusplus)
set(DEM_MARCH "x86-64-v2" CACHE STRING "Target CPU for the solver (-march); x86-64-v2 runs on any x86-64 machine of the last 15 years")
target_compile_options(dem_sim PUBLIC -march=${DEM_MARCH})
# sqrt without errno and no trap semantics: lets the pair sweep run in SIMD lanes (omp simd).
# Neither changes a computed value (IEEE results are the same; only errno and FP flags differ).
target_compile_options(dem_sim PRIVATE -fno-math-errno -fno-trapping-math)

add_executable(dem-sim main.cpp)
target_link_libraries(dem-sim PRIVATE dem_sim CLI11::CLI11)
