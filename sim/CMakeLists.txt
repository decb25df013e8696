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
  sample/make_sample.cpp
  scene/toml_reader.cpp
  scene/scene_loader.cpp
  scene/scene_overrides.cpp
  effects/registry.cpp
  effects/gravity/gravity.cpp
  effects/bonds/bond_settings.cpp
  effects/crushing/crushing_settings.cpp
  effects/rolling/rolling_resistance.cpp
  effects/viscous/viscous_damping.cpp
  run/prepare_run.cpp
  run/describe_run.cpp
  run/run_steps.cpp
  run/resume_run.cpp
  run/continue_run.cpp
  sweep/sweep_plan.cpp
  sweep/sweep_points.cpp
  sweep/sweep_local.cpp
  sweep/sweep_emit.cpp
  run/state_checks.cpp
)
# Effects that can be compiled out (DESIGN: a scene without them runs as fast as a build that
# has neither). Off, each one's build() is a stub that refuses a scene naming it; its settings
# still parse, so the scene's keys are checked either way.
if(DEM_WITH_BONDS)
  target_sources(dem_sim PRIVATE effects/bonds/parallel_bonds.cpp effects/bonds/bond_install.cpp effects/bonds/make_bonds.cpp)
else()
  target_sources(dem_sim PRIVATE effects/bonds/bonds_off.cpp)
endif()
if(DEM_WITH_CRUSHING)
  target_sources(dem_sim PRIVATE effects/crushing/crushing.cpp effects/crushing/fragments.cpp effects/crushing/make_crushing.cpp)
else()
  target_sources(dem_sim PRIVATE effects/crushing/crushing_off.cpp)
endif()
# MPI: one run across ranks (distributed/). Off, dem-sim has no MPI at all and runs in one process.
if(DEM_WITH_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
  target_sources(dem_sim PRIVATE distributed/slab_domain.cpp)
  target_link_libraries(dem_sim PUBLIC MPI::MPI_CXX)
  target_compile_definitions(dem_sim PUBLIC DEM_WITH_MPI)
endif()
target_include_directories(dem_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dem_sim PUBLIC dem_events Eigen3::Eigen OpenMP::OpenMP_CXX tomlplusplus::tomlplusplus)
# The sweeps are SIMD loops, so the vector width matters (bench/README.md: x86-64-v4, AVX-512,
# runs the peers' scene about 1.2x faster than x86-64-v2, whole process, on this project's
# machines). auto picks the
# highest x86-64 level the build machine runs, as GROMACS picks its SIMD by default; a binary
# meant for other machines is built with -DDEM_MARCH=x86-64-v2 (any x86-64 of the last 15
# years) or the target's own level. -march=native is not the default: on AVX-512 processors
# GCC then prefers 256-bit vectors, which measured slower than v2 here.
set(DEM_MARCH "auto" CACHE STRING "Target CPU for the solver (-march=...); auto: the build machine's x86-64 level")
if(DEM_MARCH STREQUAL "auto")
  try_run(dem_x86_level dem_x86_level_compiled ${CMAKE_BINARY_DIR}/x86_level
          ${PROJECT_SOURCE_DIR}/cmake/x86_level.cpp)
  if(dem_x86_level_compiled AND dem_x86_level GREATER_EQUAL 2 AND dem_x86_level LESS_EQUAL 4)
    set(dem_march "x86-64-v${dem_x86_level}")
  else()
    set(dem_march "native")  # not an x86-64 processor, or a compiler without the level test
  endif()
  message(STATUS "DEM_MARCH=auto: -march=${dem_march}")
else()
  set(dem_march "${DEM_MARCH}")
endif()
target_compile_options(dem_sim PUBLIC -march=${dem_march})
# The SIMD sweeps load each pair's particles from scattered places. GCC 12's generic tuning packs
# such operands from scalar loads; the processor's gather instructions ran the peers' scene 13 %
# faster here (bench/README.md, session 21) and late scene 2 as fast, to the same bits. Turn it
# off (-DDEM_GATHER=OFF) on Intel processors whose Downfall (GDS) microcode mitigation slows
# gathers; other compilers keep their own choice.
option(DEM_GATHER "SIMD gather instructions in the sweeps (GCC: -mtune-ctrl=use_gather)" ON)
if(DEM_GATHER AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-mtune-ctrl=use_gather dem_has_use_gather)
  if(dem_has_use_gather)
    target_compile_options(dem_sim PUBLIC -mtune-ctrl=use_gather)
  endif()
endif()
# sqrt without errno and no trap semantics: lets the pair sweep run in SIMD lanes (omp simd).
# Neither changes a computed value (IEEE results are the same; only errno and FP flags differ).
# No fused multiply-adds: GCC fuses differently in a loop's SIMD body and its scalar remainder,
# and where a thread's share of a sweep starts decides which pairs fall in which, so with FMA a
# run on 2 threads drifts from the same run on 1 at rounding level (tests/test_bonds.cpp).
target_compile_options(dem_sim PRIVATE -fno-math-errno -fno-trapping-math -ffp-contract=off)

add_executable(dem-sim main.cpp)
# dem_export (export/, defined later): `dem-sim export`, which alone needs replay.
target_link_libraries(dem-sim PRIVATE dem_sim dem_export CLI11::CLI11)
