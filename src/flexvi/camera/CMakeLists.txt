flexvi_area(camera
  SOURCES camera.cc
  DEPS flexvi_core Eigen3::Eigen Ceres::ceres
  TESTS camera_test.cc)
if(TARGET flexvi_camera_test)
  target_link_libraries(flexvi_camera_test PRIVATE opencv_calib3d)
endif()
