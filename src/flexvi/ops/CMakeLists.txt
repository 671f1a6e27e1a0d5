# The operations layer: each operation's Request (its options, defined once), Run and
# Result, which the command line, the Python module and the service adapt (docs/options.md).
flexvi_area(ops
  SOURCES option_spec.cc detection.cc calibrate_camera.cc options_page.cc
          inputs.cc check_stereo.cc check_stereo_json.cc locate.cc locate_json.cc triangulate.cc remap_images.cc
          detect.cc
  DEPS flexvi_report flexvi_io flexvi_pipeline flexvi_calib flexvi_target flexvi_image flexvi_core opencv_imgproc
       nlohmann_json::nlohmann_json
  TESTS options_test.cc)
