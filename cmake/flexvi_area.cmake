# flexvi_area(NAME SOURCES a.cc ... DEPS target ... TESTS a_test.cc ...)
# Builds one area of the library as flexvi_NAME (static) and its tests, which sit
# beside the sources.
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
    gtest_discover_tests(${target}_test DISCOVERY_TIMEOUT 60)
  endif()
endfunction()
