# Aravis (GLib types included) stays inside the sources: no public header names it, so it
# is private and an installed flexvi does not make its users find it.
flexvi_area(capture
  SOURCES camera_capture.cc capture_files.cc frame_pairing.cc pixel_format.cc
  DEPS flexvi_image flexvi_core opencv_core opencv_imgproc nlohmann_json::nlohmann_json)
target_link_libraries(flexvi_capture PRIVATE PkgConfig::ARAVIS)
if(FLEXVI_BUILD_TESTS)
  # Aravis' camera simulator inside a test process (simulated_camera.h), and a program
  # that runs simulated cameras showing rendered boards for the command-line test.
  add_library(flexvi_capture_simulator STATIC simulated_camera.cc)
  target_link_libraries(flexvi_capture_simulator PUBLIC flexvi_core opencv_core PRIVATE PkgConfig::ARAVIS)
  target_include_directories(flexvi_capture_simulator PUBLIC ${PROJECT_SOURCE_DIR}/src)
  # Every test with a simulator binds GigE Vision's control port on 127.0.0.1: they hold
  # the resource lock aravis_simulator, so that ctest -j never runs two at once.
  add_executable(flexvi_capture_test capture_test.cc)
  target_link_libraries(flexvi_capture_test PRIVATE flexvi_capture flexvi_capture_simulator flexvi_synth flexvi_calib
                                                    flexvi_target GTest::gtest_main)
  gtest_discover_tests(flexvi_capture_test DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS unit TIMEOUT ${FLEXVI_UNIT_TIMEOUT} RESOURCE_LOCK aravis_simulator)
  add_executable(flexvi_simulated_cameras simulated_cameras_main.cc)
  target_link_libraries(flexvi_simulated_cameras PRIVATE flexvi_capture_simulator flexvi_synth)
endif()
