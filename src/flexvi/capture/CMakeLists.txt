# Aravis (GLib types included) stays inside the sources: no public header names it, so it
# is private and an installed flexvi does not make its users find it.
flexvi_area(capture
  SOURCES camera_capture.cc frame_pairing.cc pixel_format.cc
  DEPS flexvi_core opencv_core opencv_imgproc
  TESTS capture_test.cc)
target_link_libraries(flexvi_capture PRIVATE PkgConfig::ARAVIS)
if(FLEXVI_BUILD_TESTS)
  # Aravis' camera simulator inside a test process (simulated_camera.h), and a program
  # that runs simulated cameras showing rendered boards for the command-line test.
  add_library(flexvi_capture_simulator STATIC simulated_camera.cc)
  target_link_libraries(flexvi_capture_simulator PUBLIC flexvi_core opencv_core PRIVATE PkgConfig::ARAVIS)
  target_include_directories(flexvi_capture_simulator PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(flexvi_capture_test PRIVATE flexvi_capture_simulator flexvi_synth flexvi_calib flexvi_target)
  add_executable(flexvi_simulated_cameras simulated_cameras_main.cc)
  target_link_libraries(flexvi_simulated_cameras PRIVATE flexvi_capture_simulator flexvi_synth)
endif()
