flexvi_area(service
  SOURCES registry.cc calibration_job.cc capture_job.cc service.cc client.cc curve_keys.cc
  DEPS flexvi_capture flexvi_ops flexvi_pipeline flexvi_io flexvi_calib flexvi_handeye flexvi_target flexvi_core nlohmann_json::nlohmann_json opencv_core
  TESTS registry_test.cc service_test.cc)
# SQLite and ZeroMQ stay inside the service's sources (no public header names them), so
# they are private: an installed flexvi does not make its users find them.
target_link_libraries(flexvi_service PRIVATE SQLite::SQLite3 PkgConfig::ZMQ)
target_include_directories(flexvi_service PRIVATE ${CPPZMQ_INCLUDE_DIR})
target_compile_definitions(flexvi_service PRIVATE FLEXVI_VERSION="${PROJECT_VERSION}")
if(FLEXVI_BUILD_TESTS)
  target_link_libraries(flexvi_service_test PRIVATE flexvi_synth SQLite::SQLite3 opencv_imgcodecs)
  # The stereo and hand-eye jobs are compared with the command line's JSON and files.
  target_compile_definitions(flexvi_service_test PRIVATE FLEXVI_BIN="$<TARGET_FILE:flexvi>")
  add_dependencies(flexvi_service_test flexvi)
endif()
if(FLEXVI_BUILD_TESTS)
  # The capture op against Aravis' simulator: its own executable, holding the simulator's
  # resource lock (src/flexvi/capture/CMakeLists.txt).
  add_executable(flexvi_service_capture_test capture_job_test.cc)
  target_link_libraries(flexvi_service_capture_test PRIVATE flexvi_service flexvi_capture_simulator flexvi_synth
                                                            flexvi_io GTest::gtest_main)
  gtest_discover_tests(flexvi_service_capture_test DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS unit TIMEOUT ${FLEXVI_UNIT_TIMEOUT} RESOURCE_LOCK aravis_simulator)
endif()
