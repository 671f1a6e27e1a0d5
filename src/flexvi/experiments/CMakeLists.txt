flexvi_area(experiments
  SOURCES true_intrinsics.cc
  DEPS flexvi_calib flexvi_core
  TESTS true_intrinsics_test.cc)
if(TARGET flexvi_experiments_test)
  target_link_libraries(flexvi_experiments_test PRIVATE flexvi_synth)
endif()
