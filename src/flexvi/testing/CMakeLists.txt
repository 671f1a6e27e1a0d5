# flexvi_testing: what tests and benchmarks compare with (OpenCV's own solvers run on the
# same input). Production code does not link it; it is neither installed nor exported.
add_library(flexvi_testing STATIC opencv_reference.cc)
target_link_libraries(flexvi_testing PUBLIC flexvi_calib opencv_calib3d)
target_compile_options(flexvi_testing PRIVATE -Wall -Wextra)
set_target_properties(flexvi_testing PROPERTIES POSITION_INDEPENDENT_CODE ON)
