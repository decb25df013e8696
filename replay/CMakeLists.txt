# replay/: dem-replay. dem_replay_lib rebuilds the state at any step from a log (snapshots +
# events) and writes frames; it reads logs through dem_events only, never the solver.
add_library(dem_replay_lib STATIC
  replay_state.cpp
  frames.cpp
  replay_writer.cpp
)
target_include_directories(dem_replay_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dem_replay_lib PUBLIC dem_events)

add_executable(dem-replay dem_replay_main.cpp)
target_link_libraries(dem-replay PRIVATE dem_replay_lib CLI11::CLI11)
