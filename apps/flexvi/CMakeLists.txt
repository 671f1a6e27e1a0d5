add_executable(flexvi main.cc common.cc calibrate_camera.cc detect.cc undistort.cc synth_camera.cc demo.cc calibrate_handeye.cc synth_handeye.cc
  calibrate_stereo.cc rectify.cc triangulate.cc check_stereo.cc locate.cc
  experiment_true_intrinsics.cc experiment_handeye_outliers.cc
  experiment_stereo_repeatability.cc serve.cc client.cc keygen.cc board.cc report.cc compare.cc capture.cc validate.cc options.cc)
target_link_libraries(flexvi PRIVATE flexvi_capture flexvi_service flexvi_ops flexvi_pipeline flexvi_io flexvi_experiments flexvi_report flexvi_handeye flexvi_calib flexvi_target flexvi_synth flexvi_image flexvi_core
  opencv_imgproc opencv_calib3d nlohmann_json::nlohmann_json)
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
  # Every command line of README.md as documented (exit code 77 without ../shared/data).
  add_test(NAME flexvi_readme_cli_test
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/readme_cli_test.py $<TARGET_FILE:flexvi> ${PROJECT_SOURCE_DIR}/../shared/data)
  set_tests_properties(flexvi_readme_cli_test PROPERTIES LABELS cli TIMEOUT ${FLEXVI_CLI_TIMEOUT} SKIP_RETURN_CODE 77)
  # docs/options.md is what the option tables print: fails when the committed page differs.
  add_test(NAME flexvi_OptionsPage_test
    COMMAND ${CMAKE_COMMAND} -DFLEXVI=$<TARGET_FILE:flexvi> -DPAGE=${PROJECT_SOURCE_DIR}/docs/options.md
            -P ${CMAKE_CURRENT_SOURCE_DIR}/options_page_test.cmake)
  set_tests_properties(flexvi_OptionsPage_test PROPERTIES LABELS cli TIMEOUT 60)
endif()
install(TARGETS flexvi RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(FLEXVI_BUILD_TESTS)
  # flexvi serve end to end (docs/service.md): Debian's python3-zmq and python3-pytest.
  add_test(NAME flexvi_serve_test
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/serve_test.py)
  # The Python client's capture job runs against Aravis' simulator (flexvi_simulated_cameras).
  set_tests_properties(flexvi_serve_test PROPERTIES LABELS service TIMEOUT 900
    ENVIRONMENT "FLEXVI=$<TARGET_FILE:flexvi>;FLEXVI_SIMULATOR=$<TARGET_FILE:flexvi_simulated_cameras>"
    RESOURCE_LOCK aravis_simulator)
  # A separate CMake project builds against `cmake --install` into a temporary prefix.
  add_test(NAME flexvi_install_test
    COMMAND bash ${PROJECT_SOURCE_DIR}/apps/install_test/install_test.sh ${PROJECT_BINARY_DIR}
            ${PROJECT_SOURCE_DIR}/apps/install_test)
  set_tests_properties(flexvi_install_test PROPERTIES LABELS install TIMEOUT ${FLEXVI_INSTALL_TIMEOUT})
  add_test(NAME flexvi_report_browser_test
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/report_browser_test.sh $<TARGET_FILE:flexvi> ${PROJECT_SOURCE_DIR}/../shared/data)
  set_tests_properties(flexvi_report_browser_test PROPERTIES LABELS cli TIMEOUT ${FLEXVI_CLI_TIMEOUT})
endif()
if(FLEXVI_BUILD_TESTS)
  # flexvi capture against Aravis' GigE Vision simulator showing rendered boards
  # (src/flexvi/capture/simulated_cameras_main.cc); exit code 77 when it cannot run here.
  add_test(NAME flexvi_capture_cli_test
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/capture_test.sh $<TARGET_FILE:flexvi> $<TARGET_FILE:flexvi_simulated_cameras>)
  set_tests_properties(flexvi_capture_cli_test PROPERTIES LABELS cli TIMEOUT ${FLEXVI_CLI_TIMEOUT} SKIP_RETURN_CODE 77
    RESOURCE_LOCK aravis_simulator)
endif()
