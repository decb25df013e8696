# events/: the run log (schema, writer, reader). Depends on SQLite only.
add_library(dem_events STATIC
  log_schema.cpp
  log_writer.cpp
  log_reader.cpp
)
target_include_directories(dem_events PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dem_events PUBLIC SQLite::SQLite3)
