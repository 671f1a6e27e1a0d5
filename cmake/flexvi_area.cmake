# Seconds a test may take before ctest fails it (on the 2-core CI machine, -j2).
set(FLEXVI_UNIT_TIMEOUT 300 CACHE STRING "timeout of a unit test (s)")
set(FLEXVI_REAL_DATA_TIMEOUT 900 CACHE STRING "timeout of a test on ../shared/data (s)")
set(FLEXVI_CLI_TIMEOUT 1500 CACHE STRING "timeout of the command-line test (s)")
set(FLEXVI_PYTHON_TIMEOUT 1200 CACHE STRING "timeout of the Python module's tests (s)")

# flexvi_area(NAME SOURCES a.cc ... DEPS target ... TESTS a_test.cc ...)
# Builds one area of the library as flexvi_NAME (static) and its tests, which sit
# beside the sources. Tests in suites named *RealTest read ../shared/data and carry the
# ctest label real_data; all others are labelled unit. Every test has a timeout
# (FLEXVI_UNIT_TIMEOUT, FLEXVI_REAL_DATA_TIMEOUT seconds).
function(flexvi_area NAME)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;TESTS" ${ARGN})
  set(target flexvi_${NAME})
  add_library(${target} STATIC ${ARG_SOURCES})
  target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(${target} PUBLIC ${ARG_DEPS})
  target_compile_options(${target} PRIVATE -Wall -Wextra)
  if(FLEXVI_BUILD_TESTS AND ARG_TESTS)
    add_executable(${target}_test ${ARG_TESTS})
    target_link_libraries(${target}_test PRIVATE ${target} GTest::gtest_main)
    target_compile_definitions(${target}_test PRIVATE
      FLEXVI_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
    gtest_discover_tests(${target}_test DISCOVERY_TIMEOUT 60 TEST_FILTER "-*RealTest.*"
      PROPERTIES LABELS unit TIMEOUT ${FLEXVI_UNIT_TIMEOUT})
    gtest_discover_tests(${target}_test DISCOVERY_TIMEOUT 60 TEST_FILTER "*RealTest.*"
      PROPERTIES LABELS real_data TIMEOUT ${FLEXVI_REAL_DATA_TIMEOUT})
  endif()
endfunction()
