flexvi_area(core
  SOURCES bootstrap.cc files.cc finite_check.cc output_set.cc parallel.cc process.cc text.cc
  DEPS Threads::Threads nlohmann_json::nlohmann_json
  TESTS bootstrap_test.cc files_test.cc finite_check_test.cc output_set_test.cc process_test.cc text_test.cc)
