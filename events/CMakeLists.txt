# events/: the run log (schema, writer, reader) and what every tool shares (program.h: the
# version, the command-line conventions; text_formats.h: CSV fields, JSON strings). Depends on
# SQLite and the CLI11 header.
add_library(dem_events STATIC
  log_schema.cpp
  log_file.cpp
  log_writer.cpp
  sqlite_calls.cpp
  log_reader.cpp
  text_formats.cpp
  ${DEM_VERSION_SOURCE}
)
add_dependencies(dem_events dem_version_stamp)
target_include_directories(dem_events PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dem_events PUBLIC SQLite::SQLite3 CLI11::CLI11)
