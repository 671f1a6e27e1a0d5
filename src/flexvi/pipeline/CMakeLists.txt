flexvi_area(pipeline
  SOURCES image_sets.cc camera_pipeline.cc stereo_pipeline.cc handeye_calibration.cc
  DEPS flexvi_experiments flexvi_calib flexvi_handeye flexvi_target flexvi_core opencv_calib3d
  TESTS pipeline_test.cc)
if(TARGET flexvi_pipeline_test)
  target_link_libraries(flexvi_pipeline_test PRIVATE flexvi_synth opencv_imgcodecs)
endif()
