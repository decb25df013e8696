# bench/: dem-bench, speed, memory and accuracy figures (never part of the tests).
add_executable(dem-bench main.cpp accuracy.cpp cores.cpp)
target_link_libraries(dem-bench PRIVATE dem_sim dem_analysis_lib CLI11::CLI11)
