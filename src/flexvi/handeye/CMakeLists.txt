flexvi_area(handeye
  SOURCES pose_set.cc movements.cc park_martin.cc tsai_lenz.cc horaud.cc andreff.cc daniilidis.cc robot_world.cc pose_consistency_refine.cc reprojection_refine.cc calibrate_handeye.cc
  DEPS flexvi_camera flexvi_geometry flexvi_core Ceres::ceres opencv_calib3d nlohmann_json::nlohmann_json
  TESTS handeye_test.cc pose_set_test.cc)
if(TARGET flexvi_handeye_test)
  target_link_libraries(flexvi_handeye_test PRIVATE flexvi_synth)
endif()
