# replay/: dem-replay. dem_replay_lib rebuilds the state at any step from a log (snapshots +
# events) and writes frames; it reads logs through dem_events only, never the solver.
add_library(dem_replay_lib STATIC
  replay_state.cpp
  frames.cpp
  replay_writer.cpp
)
target_include_directories(dem_replay_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dem_replay_lib PUBLIC dem_events PRIVATE dem_plot)

# The browser viewer's data (--html): apart from dem_replay_lib so that only it needs
# dem_analysis_lib (for dem-analyze's band), which in turn needs no solver either.
add_library(dem_replay_html STATIC html_viewer.cpp)
target_link_libraries(dem_replay_html PUBLIC dem_replay_lib dem_analysis_lib)

# --serve's HTTP server: cpp-httplib, Debian's libcpp-httplib-dev (scripts/install-deps).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
find_package(Threads REQUIRED)
add_library(dem_replay_serve STATIC viewer_server.cpp)
target_link_libraries(dem_replay_serve PUBLIC dem_replay_html PRIVATE PkgConfig::HTTPLIB Threads::Threads)

add_executable(dem-replay dem_replay_main.cpp)
target_link_libraries(dem-replay PRIVATE dem_replay_html dem_replay_serve CLI11::CLI11)
# The page's script and HTML, bundled from web/ at build time (web/CMakeLists.txt).
target_compile_definitions(dem-replay PRIVATE DEM_WEB_ASSETS_DIR="${DEM_WEB_ASSETS_DIR}")
if(TARGET dem_web)
  add_dependencies(dem-replay dem_web)
endif()
