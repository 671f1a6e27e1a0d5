cmake_minimum_required(VERSION 3.22)  # gtest_discover_tests TEST_FILTER (test labels)
project(flexvi VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(FLEXVI_BUILD_TESTS "Build unit tests" ON)
option(FLEXVI_BUILD_BENCH "Build benchmarks" ON)
# libFuzzer targets of the input parsers (clang only; scripts/fuzz.sh sets it up).
option(FLEXVI_FUZZ "Build the fuzz targets in fuzz/" OFF)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d aruco)  # aruco: libopencv-contrib-dev
find_package(Ceres 2 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 QUIET)
find_package(Threads REQUIRED)
# flexvi serve: its registry (SQLite) and its transport (ZeroMQ, cppzmq's header).
find_package(SQLite3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)
find_path(CPPZMQ_INCLUDE_DIR zmq.hpp REQUIRED)
if(FLEXVI_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  include(GoogleTest)
endif()

include(cmake/flexvi_area.cmake)

add_subdirectory(src/flexvi)
add_subdirectory(apps/flexvi)
if(FLEXVI_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(FLEXVI_FUZZ)
  add_subdirectory(fuzz)
endif()
