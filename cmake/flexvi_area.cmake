# Seconds a test may take before ctest fails it (on the 2-core CI machine, -j2).
set(FLEXVI_UNIT_TIMEOUT 300 CACHE STRING "timeout of a unit test (s)")
set(FLEXVI_REAL_DATA_TIMEOUT 900 CACHE STRING "timeout of a test on ../shared/data (s)")
set(FLEXVI_CLI_TIMEOUT 1500 CACHE STRING "timeout of the command-line test (s)")
set(FLEXVI_PYTHON_TIMEOUT 1200 CACHE STRING "timeout of the Python module's tests (s)")
set(FLEXVI_INSTALL_TIMEOUT 900 CACHE STRING "timeout of the install test (s)")
include(GNUInstallDirs)

# flexvi_area(NAME SOURCES a.cc ... DEPS target ... TESTS a_test.cc ...)
# Builds one area of the library as flexvi_NAME (shared, or static with
# -DFLEXVI_SHARED=OFF), installed and exported as flexvi::NAME, and its tests, which sit
# beside the sources. Tests in suites named *RealTest read ../shared/data and carry the
# ctest label real_data; all others are labelled unit. Every test has a timeout
# (FLEXVI_UNIT_TIMEOUT, FLEXVI_REAL_DATA_TIMEOUT seconds).
function(flexvi_area NAME)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;TESTS" ${ARGN})
  set(target flexvi_${NAME})
  if(FLEXVI_SHARED)
    add_library(${target} SHARED ${ARG_SOURCES})
  else()
    add_library(${target} STATIC ${ARG_SOURCES})
  endif()
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${target} PUBLIC ${ARG_DEPS})
  target_compile_options(${target} PRIVATE -Wall -Wextra)
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${NAME} VERSION ${PROJECT_VERSION}
                                             SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
  install(TARGETS ${target} EXPORT flexviTargets
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  set_property(GLOBAL APPEND PROPERTY FLEXVI_AREA_TARGETS ${target})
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
