# plot/: running gnuplot, shared by dem-analyze and dem-replay (both draw every figure with it).
add_library(dem_plot STATIC
  gnuplot.cpp
)
target_include_directories(dem_plot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
