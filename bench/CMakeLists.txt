# bench/: dem-bench, speed and memory figures (never part of the tests).
add_executable(dem-bench main.cpp accuracy.cpp)
target_link_libraries(dem-bench PRIVATE dem_sim CLI11::CLI11)
