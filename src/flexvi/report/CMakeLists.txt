flexvi_area(report
  SOURCES figures.cc html.cc plot.cc report.cc result_schema.cc stereo_report.cc comparison_report.cc handeye_report.cc
          true_intrinsics_report.cc handeye_outliers_report.cc stereo_repeatability_report.cc
  DEPS flexvi_calib flexvi_target flexvi_image flexvi_core opencv_imgproc opencv_calib3d nlohmann_json::nlohmann_json
  TESTS figures_test.cc report_test.cc)
if(TARGET flexvi_report_test)
  target_link_libraries(flexvi_report_test PRIVATE flexvi_synth flexvi_io flexvi_experiments)
endif()
