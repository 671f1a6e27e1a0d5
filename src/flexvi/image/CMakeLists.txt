# Image files in and out (image_codec.h): JPEGs decoded with libjpeg, PNGs with libpng, everything else
# through OpenCV's imgcodecs, loaded with dlopen on first use. No production target links
# opencv_imgcodecs (its ~140 libraries cost every command 0.13 s at start-up); the tests
# do, to compare with cv::imdecode.
flexvi_area(image
  SOURCES image_codec.cc image_header.cc
  DEPS flexvi_core opencv_core
  TESTS image_codec_test.cc image_header_test.cc)
# libjpeg, libpng and libdl stay inside image_codec.cc (no public header names them): private.
target_link_libraries(flexvi_image PRIVATE JPEG::JPEG PNG::PNG ${CMAKE_DL_LIBS})
# The file name dlopen loads: the SONAME of the imgcodecs flexvi is built against.
set(_imgcodecs_soname "")
get_target_property(_imgcodecs_configs opencv_imgcodecs IMPORTED_CONFIGURATIONS)
foreach(_config ${_imgcodecs_configs} NOCONFIG)
  get_target_property(_soname opencv_imgcodecs IMPORTED_SONAME_${_config})
  if(_soname AND NOT _imgcodecs_soname)
    set(_imgcodecs_soname ${_soname})
  endif()
endforeach()
if(NOT _imgcodecs_soname)
  get_target_property(_imgcodecs_soname opencv_imgcodecs IMPORTED_SONAME)
endif()
if(NOT _imgcodecs_soname)
  message(FATAL_ERROR "cannot tell the SONAME of OpenCV's imgcodecs (IMPORTED_SONAME of opencv_imgcodecs)")
endif()
message(STATUS "flexvi loads OpenCV's image codecs on first use: ${_imgcodecs_soname}")
target_compile_definitions(flexvi_image PRIVATE FLEXVI_IMGCODECS_SONAME="${_imgcodecs_soname}")
if(TARGET flexvi_image_test)
  target_link_libraries(flexvi_image_test PRIVATE opencv_imgcodecs JPEG::JPEG PNG::PNG ${CMAKE_DL_LIBS})
  target_compile_definitions(flexvi_image_test PRIVATE FLEXVI_IMGCODECS_SONAME="${_imgcodecs_soname}")
endif()
