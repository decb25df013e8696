# DEM for grain crushing and compaction bands. One target per folder; see docs/ and README.md.
cmake_minimum_required(VERSION 3.25)
project(dem_compaction VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

option(DEM_BUILD_TESTS "Build the Catch2 test suite" ON)
option(DEM_BUILD_BENCH "Build dem-bench" ON)
option(DEM_BUILD_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; see scripts/fuzz)" OFF)
option(DEM_WITH_BONDS "Build the parallel-bonds effect (off: a scene with [bonds] is refused)" ON)
option(DEM_WITH_CRUSHING "Build the grain-crushing effect (off: a scene with [crushing] is refused)" ON)
option(DEM_WITH_MPI "Build dem-sim to run one scene across MPI ranks (mpirun; needs libopenmpi-dev; docs/MPI-PLAN.md)" OFF)
option(DEM_BUILD_WEB "Bundle dem-replay --html's browser viewer (needs node and npm; off: --html says it is missing)" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(SQLite3 REQUIRED)
find_package(OpenMP REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)

add_compile_options(-Wall -Wextra)
if(DEM_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "DEM_BUILD_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++, or run scripts/fuzz")
  endif()
  # Every library is instrumented for coverage and checked by ASan and UBSan.
  add_compile_options(-fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_definitions(DEM_VERSION="${PROJECT_VERSION}")
# The commit behind the build, for --version and run.program_version (cmake/version.cmake):
# looked up at every build, one small source recompiled only when it changes.
set(DEM_VERSION_SOURCE ${CMAKE_BINARY_DIR}/generated/program_version.cpp)
add_custom_target(dem_version_stamp
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${DEM_VERSION_SOURCE}
          -DVERSION=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${DEM_VERSION_SOURCE}
  COMMENT "" VERBATIM)

add_subdirectory(events)
set(DEM_WEB_ASSETS_DIR ${CMAKE_BINARY_DIR}/web/dist)
if(DEM_BUILD_WEB)
  add_subdirectory(web)
endif()
add_subdirectory(sim)
add_subdirectory(plot)
add_subdirectory(replay)
add_subdirectory(export)
add_subdirectory(analysis)
if(DEM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(DEM_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
if(DEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# One run across 1-4 MPI ranks gives the one-process log (tests/mpi_ranks.sh; scripts/test
# builds this configuration in build-mpi/).
if(DEM_WITH_MPI)
  enable_testing()
  add_test(NAME mpi_ranks COMMAND bash ${PROJECT_SOURCE_DIR}/tests/mpi_ranks.sh $<TARGET_FILE:dem-sim>
           ${PROJECT_SOURCE_DIR}/tests/mpi/column.toml)
  add_test(NAME mpi_ranks_bonded COMMAND bash ${PROJECT_SOURCE_DIR}/tests/mpi_ranks.sh $<TARGET_FILE:dem-sim>
           ${PROJECT_SOURCE_DIR}/tests/mpi/bonded-column.toml)
  # Crushing takes the worst-loaded grains out as the step grows: it blows up at 4x the estimate.
  add_test(NAME mpi_ranks_crushing COMMAND ${CMAKE_COMMAND} -E env UNSTABLE_SAFETY=4 bash
           ${PROJECT_SOURCE_DIR}/tests/mpi_ranks.sh $<TARGET_FILE:dem-sim> ${PROJECT_SOURCE_DIR}/tests/mpi/crushing-column.toml)
  add_test(NAME mpi_ranks_soften COMMAND ${CMAKE_COMMAND} -E env UNSTABLE_SAFETY=4 bash
           ${PROJECT_SOURCE_DIR}/tests/mpi_ranks.sh $<TARGET_FILE:dem-sim> ${PROJECT_SOURCE_DIR}/tests/mpi/soften-column.toml)
  set_tests_properties(mpi_ranks mpi_ranks_bonded mpi_ranks_crushing mpi_ranks_soften PROPERTIES LABELS mpi TIMEOUT 300)
endif()
