flexvi_area(core
  SOURCES files.cc parallel.cc
  DEPS Threads::Threads
  TESTS files_test.cc)
