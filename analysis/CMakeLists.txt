# analysis/: dem-analyze. dem_analysis_lib holds the pure computations (testable without files)
# and the report writer; it reads logs through dem_events only, never the solver.
add_library(dem_analysis_lib STATIC
  stats.cpp
  stress_drops.cpp
  crushed_radius.cpp
  band.cpp
  front.cpp
  elastic.cpp
  fabric.cpp
  analyze.cpp
  report_parts.cpp
  report_tables.cpp
  report_json.cpp
  report_text.cpp
  report_figures.cpp
  report_files.cpp
  sweep_summary.cpp
  sweep_headlines.cpp
)
target_include_directories(dem_analysis_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dem_analysis_lib PUBLIC dem_events PRIVATE dem_plot)

add_executable(dem-analyze dem_analyze_main.cpp)
# dem_replay_lib for its rules, which refuse events they cannot apply.
target_link_libraries(dem-analyze PRIVATE dem_analysis_lib dem_replay_lib CLI11::CLI11)
