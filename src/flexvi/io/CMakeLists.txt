flexvi_area(io
  SOURCES calibration_json.cc experiment_json.cc camera_yaml.cc stereo_yaml.cc opencv_storage.cc point_csv.cc json_values.cc handeye_yaml.cc printable_board.cc
  DEPS flexvi_pipeline flexvi_experiments flexvi_calib flexvi_camera opencv_core nlohmann_json::nlohmann_json
  TESTS camera_yaml_test.cc stereo_yaml_test.cc parse_test.cc handeye_yaml_test.cc printable_board_test.cc)
if(TARGET flexvi_io_test)
  target_link_libraries(flexvi_io_test PRIVATE flexvi_synth)
endif()
