flexvi_area(target
  SOURCES pattern.cc detect.cc detect_stages.cc symmetric_corner.cc charuco.cc aprilgrid.cc
  DEPS flexvi_image flexvi_core Eigen3::Eigen opencv_core opencv_imgproc opencv_calib3d opencv_aruco
       nlohmann_json::nlohmann_json
  TESTS detect_test.cc detect_stages_test.cc previous_detect_test.cc charuco_test.cc aprilgrid_test.cc)
# libapriltag stays inside aprilgrid.cc (no public header names it): private.
target_link_libraries(flexvi_target PRIVATE apriltag::apriltag)
if(TARGET flexvi_target_test)
  target_link_libraries(flexvi_target_test PRIVATE flexvi_synth flexvi_calib opencv_imgcodecs)
endif()
