cmake_minimum_required(VERSION 3.22)  # gtest_discover_tests TEST_FILTER (test labels)
project(flexvi VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# Position-independent code everywhere: the libraries go into shared objects and the
# Python module.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# The library's areas as shared libraries (installed, exported as flexvi::flexvi).
option(FLEXVI_SHARED "Build shared libraries" ON)
# Installed programs and libraries find the installed libraries beside them.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../lib")

option(FLEXVI_BUILD_TESTS "Build unit tests" ON)
# The Python module `flexvi` (pybind11, python/); tested with pytest under ctest.
option(FLEXVI_PYTHON "Build the Python module" ON)
option(FLEXVI_BUILD_BENCH "Build benchmarks" ON)
# libFuzzer targets of the input parsers (clang only; scripts/fuzz.sh sets it up).
option(FLEXVI_FUZZ "Build the fuzz targets in fuzz/" OFF)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# imgcodecs: not linked by flexvi's libraries and programs (src/flexvi/image loads it on
# first use), only by the tests; its SONAME is taken from here.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d aruco)  # aruco: libopencv-contrib-dev
find_package(JPEG REQUIRED)  # libjpeg62-turbo-dev: JPEGs decoded without OpenCV's imgcodecs
find_package(PNG REQUIRED)  # libpng-dev: PNGs likewise, with libpng's messages caught
find_package(Ceres 2 REQUIRED)
find_package(apriltag REQUIRED)  # AprilGrid boards: libapriltag-dev
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 QUIET)
find_package(Threads REQUIRED)
# flexvi serve: its registry (SQLite) and its transport (ZeroMQ, cppzmq's header).
find_package(SQLite3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)
find_path(CPPZMQ_INCLUDE_DIR zmq.hpp REQUIRED)
# flexvi capture: GigE Vision and USB3 Vision cameras through Aravis (libaravis-dev; its
# pkg-config file also needs libusb-1.0-0-dev).
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET aravis-0.8)
if(FLEXVI_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  include(GoogleTest)
endif()

if(FLEXVI_PYTHON)
  # Debian's interpreter when it exists (pybind11-dev, python3-numpy and python3-pytest are
  # its packages), whatever python3 comes first on PATH (e.g. pyenv's).
  if(NOT DEFINED PYTHON_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "interpreter of the Python module")
  endif()
  find_package(pybind11 2.6 CONFIG REQUIRED)
endif()

include(cmake/flexvi_area.cmake)

add_subdirectory(src/flexvi)

# flexvi::flexvi: every area of the library, for programs outside the tree
# (find_package(flexvi CONFIG REQUIRED); the install test builds one).
get_property(_flexvi_areas GLOBAL PROPERTY FLEXVI_AREA_TARGETS)
add_library(flexvi_library INTERFACE)
target_link_libraries(flexvi_library INTERFACE ${_flexvi_areas})
set_target_properties(flexvi_library PROPERTIES EXPORT_NAME flexvi)
add_library(flexvi::flexvi ALIAS flexvi_library)
install(TARGETS flexvi_library EXPORT flexviTargets)
# The public headers speak Eigen and the standard library (cv::Mat only where a caller wants
# an image). The headers that carry OpenCV or Ceres types between the library's own files,
# and the test helpers, stay inside.
install(DIRECTORY src/flexvi DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h"
        PATTERN testing EXCLUDE PATTERN reprojection_cost.h EXCLUDE PATTERN stereo_stages.h EXCLUDE
        PATTERN detect_stages.h EXCLUDE PATTERN mono_stages.h EXCLUDE PATTERN mono_solvers.h EXCLUDE
        PATTERN std_dev_assembly.h EXCLUDE
        PATTERN opencv_storage.h EXCLUDE PATTERN camera_storage.h EXCLUDE PATTERN symmetric_corner.h EXCLUDE
        PATTERN report_internal.h EXCLUDE PATTERN pixel_format.h EXCLUDE PATTERN simulated_camera.h EXCLUDE)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/flexviConfig.cmake.in ${PROJECT_BINARY_DIR}/flexviConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/flexvi)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/flexviConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(EXPORT flexviTargets NAMESPACE flexvi:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/flexvi)
install(FILES ${PROJECT_BINARY_DIR}/flexviConfig.cmake ${PROJECT_BINARY_DIR}/flexviConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/flexvi)
add_subdirectory(apps/flexvi)
if(FLEXVI_PYTHON)
  add_subdirectory(python)
endif()
if(FLEXVI_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(FLEXVI_BUILD_TESTS)
  # No production binary needs OpenCV's imgcodecs, and flexvi reading JPEGs never loads it
  # (src/flexvi/image/linked_libraries_test.cc): the libraries (when shared), the program
  # and the Python module.
  set(_production flexvi)
  if(FLEXVI_SHARED)
    list(APPEND _production ${_flexvi_areas})
  endif()
  if(FLEXVI_PYTHON)
    list(APPEND _production flexvi_python)
  endif()
  set(_production_files "")
  foreach(_target ${_production})
    list(APPEND _production_files "$<TARGET_FILE:${_target}>")
  endforeach()
  string(JOIN ":" _production_files ${_production_files})
  add_executable(flexvi_linked_libraries_test src/flexvi/image/linked_libraries_test.cc)
  target_link_libraries(flexvi_linked_libraries_test PRIVATE flexvi_core opencv_imgcodecs GTest::gtest_main)
  target_compile_definitions(flexvi_linked_libraries_test PRIVATE
    FLEXVI_PRODUCTION_BINARIES="${_production_files}" FLEXVI_BIN="$<TARGET_FILE:flexvi>")
  add_dependencies(flexvi_linked_libraries_test ${_production})
  gtest_discover_tests(flexvi_linked_libraries_test DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS unit TIMEOUT ${FLEXVI_UNIT_TIMEOUT})
endif()
if(FLEXVI_FUZZ)
  add_subdirectory(fuzz)
endif()
