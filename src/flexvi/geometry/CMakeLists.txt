flexvi_area(geometry
  SOURCES rigid3.cc
  DEPS flexvi_core Eigen3::Eigen
  TESTS rigid3_test.cc)
