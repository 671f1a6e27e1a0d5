flexvi_area(experiments
  SOURCES true_intrinsics.cc true_intrinsics_experiment.cc handeye_outliers.cc stereo_repeatability.cc
  DEPS flexvi_calib flexvi_handeye flexvi_core
  TESTS true_intrinsics_test.cc true_intrinsics_experiment_test.cc handeye_outliers_test.cc stereo_repeatability_test.cc)
if(TARGET flexvi_experiments_test)
  target_link_libraries(flexvi_experiments_test PRIVATE flexvi_synth flexvi_target)
endif()
