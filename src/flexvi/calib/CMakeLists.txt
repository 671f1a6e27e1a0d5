flexvi_area(calib
  SOURCES reprojection_cost.cc mono_calibration.cc mono_stages.cc stereo_calibration.cc stereo_geometry.cc
          target_pose.cc corner_outliers.cc stereo_stages.cc
          image_set_checks.cc compare_calibrations.cc projection_uncertainty.cc cross_validation.cc corner_residuals.cc
  DEPS flexvi_camera flexvi_geometry flexvi_target Ceres::ceres opencv_calib3d
  TESTS reprojection_cost_test.cc mono_calibration_test.cc mono_stages_test.cc stereo_calibration_test.cc stereo_stages_test.cc
        image_set_checks_test.cc compare_calibrations_test.cc projection_uncertainty_test.cc cross_validation_test.cc)
if(TARGET flexvi_calib_test)
  target_link_libraries(flexvi_calib_test PRIVATE flexvi_synth flexvi_testing)
endif()
