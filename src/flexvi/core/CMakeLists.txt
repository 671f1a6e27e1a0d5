flexvi_area(core
  SOURCES files.cc image_header.cc output_set.cc parallel.cc process.cc text.cc
  DEPS Threads::Threads
  TESTS files_test.cc output_set_test.cc process_test.cc text_test.cc)
