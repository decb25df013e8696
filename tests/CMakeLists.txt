# tests/: Catch2 (v2) tests, one executable per behaviour area, all sharing one main.
# Add a file with: dem_add_test(NAME dem_tests_xxx SOURCES test_xxx.cpp LIBS dem_xxx ...)
find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(dem_catch_main OBJECT catch_main.cpp)
target_link_libraries(dem_catch_main PUBLIC Catch2::Catch2)

function(dem_add_test)
  cmake_parse_arguments(T "" "NAME" "SOURCES;LIBS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES} $<TARGET_OBJECTS:dem_catch_main>)
  target_link_libraries(${T_NAME} PRIVATE Catch2::Catch2 ${T_LIBS})
  # Tests that write files get a private scratch directory under the build tree.
  target_compile_definitions(${T_NAME} PRIVATE
    DEM_TEST_SCRATCH="${CMAKE_CURRENT_BINARY_DIR}/scratch/${T_NAME}")
  catch_discover_tests(${T_NAME} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endfunction()

dem_add_test(NAME dem_tests_log SOURCES test_log.cpp LIBS dem_events)
dem_add_test(NAME dem_tests_crushing SOURCES test_crushing.cpp LIBS dem_sim)
