flexvi_area(report
  SOURCES figures.cc
  DEPS flexvi_core
  TESTS figures_test.cc)
