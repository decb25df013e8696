# sim/: the solver library (dem_sim) and the dem-sim command. Depends on events/, Eigen.
add_library(dem_sim STATIC
  core/particles.cpp
  core/simulation.cpp
  core/simulation_state.cpp
  neighbour/spatial_order.cpp
  neighbour/verlet_builder.cpp
  walls/walls.cpp
  integrate/time_step.cpp
  measure/measurements.cpp
  sample/packing_file.cpp
  sample/placement.cpp
  sample/radius_growth.cpp
  sample/pluviation.cpp
  sample/packing_stats.cpp
  scene/toml_reader.cpp
  scene/scene_loader.cpp
  run/runner.cpp
)
# Effects that can be compiled out (DESIGN: a scene without them runs as fast as a build that
# has neither). Off, each is replaced by a stub that refuses a scene naming it.
if(DEM_WITH_BONDS)
  target_sources(dem_sim PRIVATE bonds/parallel_bonds.cpp bonds/make_bonds.cpp)
else()
  target_sources(dem_sim PRIVATE bonds/bonds_off.cpp)
endif()
if(DEM_WITH_CRUSHING)
  target_sources(dem_sim PRIVATE crushing/crushing.cpp crushing/fragments.cpp crushing/make_crushing.cpp)
else()
  target_sources(dem_sim PRIVATE crushing/crushing_off.cpp)
endif()
target_include_directories(dem_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dem_sim PUBLIC dem_events Eigen3::Eigen OpenMP::OpenMP_CXX tomlplusplus::tomlplusplus)
set(DEM_MARCH "x86-64-v2" CACHE STRING "Target CPU for the solver (-march); x86-64-v2 runs on any x86-64 machine of the last 15 years")
target_compile_options(dem_sim PUBLIC -march=${DEM_MARCH})
# sqrt without errno and no trap semantics: lets the pair sweep run in SIMD lanes (omp simd).
# Neither changes a computed value (IEEE results are the same; only errno and FP flags differ).
target_compile_options(dem_sim PRIVATE -fno-math-errno -fno-trapping-math)

add_executable(dem-sim main.cpp)
target_link_libraries(dem-sim PRIVATE dem_sim CLI11::CLI11)
