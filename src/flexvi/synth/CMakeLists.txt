flexvi_area(synth
  SOURCES render.cc handeye_poses.cc projected_views.cc truth_comparison.cc
  DEPS flexvi_calib flexvi_handeye flexvi_camera flexvi_geometry flexvi_target flexvi_image opencv_core opencv_imgproc
       opencv_calib3d nlohmann_json::nlohmann_json
  TESTS truth_comparison_test.cc)
