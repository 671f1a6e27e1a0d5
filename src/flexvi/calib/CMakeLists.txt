flexvi_area(calib
  SOURCES reprojection_cost.cc std_dev.cc std_dev_assembly.cc
          mono_calibration.cc mono_stages.cc mono_linearisation.cc mono_normal_equations.cc mono_chord_solver.cc
          mono_ceres_solver.cc mono_std_dev.cc stereo_calibration.cc stereo_geometry.cc
          target_pose.cc corner_outliers.cc stereo_stages.cc
          image_set_checks.cc compare_calibrations.cc projection_uncertainty.cc cross_validation.cc locate.cc remap.cc
          corner_residuals.cc board_point_residuals.cc stereo_cross_validation.cc
  DEPS flexvi_camera flexvi_geometry flexvi_target Ceres::ceres opencv_calib3d
  TESTS reprojection_cost_test.cc mono_calibration_test.cc mono_stages_test.cc stereo_calibration_test.cc stereo_stages_test.cc
        image_set_checks_test.cc compare_calibrations_test.cc projection_uncertainty_test.cc cross_validation_test.cc
        locate_test.cc remap_test.cc board_point_residuals_test.cc stereo_cross_validation_test.cc)
if(TARGET flexvi_calib_test)
  target_link_libraries(flexvi_calib_test PRIVATE flexvi_synth flexvi_testing)
endif()
