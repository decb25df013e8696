# export/: `dem-sim export`, the state at a step of a run rebuilt from its log (replay) written
# as a packing (sim's format), a LAMMPS dump or a VTK file. Only the dem-sim command links it:
# the solver library (dem_sim) never depends on replay, and replay never on the solver.
add_library(dem_export STATIC log_export.cpp)
target_include_directories(dem_export PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dem_export PUBLIC dem_sim dem_replay_lib CLI11::CLI11)
