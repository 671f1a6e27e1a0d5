add_executable(flexvi main.cc common.cc calibrate_camera.cc detect.cc undistort.cc synth_camera.cc demo.cc calibrate_handeye.cc synth_handeye.cc
  calibrate_stereo.cc rectify.cc triangulate.cc check_stereo.cc locate.cc
  experiment_true_intrinsics.cc experiment_handeye_outliers.cc
  experiment_stereo_repeatability.cc report.cc compare.cc)
target_link_libraries(flexvi PRIVATE flexvi_io flexvi_experiments flexvi_report flexvi_handeye flexvi_calib flexvi_target flexvi_synth flexvi_core
  opencv_imgproc opencv_imgcodecs opencv_calib3d nlohmann_json::nlohmann_json)
target_compile_options(flexvi PRIVATE -Wall -Wextra)
set_target_properties(flexvi PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
if(FLEXVI_BUILD_TESTS)
  add_test(NAME flexvi_cli_test
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:flexvi> ${PROJECT_SOURCE_DIR}/../shared/data)
  set_tests_properties(flexvi_cli_test PROPERTIES LABELS cli TIMEOUT ${FLEXVI_CLI_TIMEOUT})
endif()
if(FLEXVI_BUILD_TESTS)
  add_test(NAME flexvi_cli_input_test
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_input_test.sh $<TARGET_FILE:flexvi> ${PROJECT_SOURCE_DIR}/../shared/data)
  set_tests_properties(flexvi_cli_input_test PROPERTIES LABELS cli TIMEOUT ${FLEXVI_CLI_TIMEOUT})
endif()
if(FLEXVI_BUILD_TESTS)
  add_test(NAME flexvi_report_browser_test
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/report_browser_test.sh $<TARGET_FILE:flexvi> ${PROJECT_SOURCE_DIR}/../shared/data)
  set_tests_properties(flexvi_report_browser_test PROPERTIES LABELS cli TIMEOUT ${FLEXVI_CLI_TIMEOUT})
endif()
