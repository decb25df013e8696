// The one Catch2 main shared by every test executable (see dem_add_test in CMakeLists.txt).
#define CATCH_CONFIG_MAIN
#include <catch2/catch.hpp>
