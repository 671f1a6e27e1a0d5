# The Python module `flexvi` (pybind11): flexvi/_flexvi*.so and flexvi/__init__.py in
# build/python, which scripts/setup.sh puts on the interpreter's path (docs/python.md).
# Built against Debian's interpreter (/usr/bin/python3) when it exists, and tested with it.
set(_flexvi_py_files __init__.py _arguments.py service_client.py)
pybind11_add_module(flexvi_python MODULE NO_EXTRAS flexvi_module.cc)
target_link_libraries(flexvi_python PRIVATE flexvi_ops flexvi_pipeline flexvi_io flexvi_experiments
  flexvi_synth flexvi_calib flexvi_handeye flexvi_target flexvi_image flexvi_core opencv_imgproc)
target_compile_options(flexvi_python PRIVATE -Wall -Wextra)
set_target_properties(flexvi_python PROPERTIES
  OUTPUT_NAME _flexvi
  CXX_VISIBILITY_PRESET hidden
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/flexvi)
foreach(f ${_flexvi_py_files})
  configure_file(flexvi/${f} ${PROJECT_BINARY_DIR}/python/flexvi/${f} COPYONLY)
endforeach()

if(FLEXVI_BUILD_TESTS)
  # pytest with the interpreter the module was built for; PYTHONPATH points at the build.
  add_test(NAME flexvi_python_test
    COMMAND ${PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR}/python)
  set_tests_properties(flexvi_python_test PROPERTIES
    LABELS python TIMEOUT ${FLEXVI_PYTHON_TIMEOUT}
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;FLEXVI_BIN=$<TARGET_FILE:flexvi>;FLEXVI_SHARED_DATA=${PROJECT_SOURCE_DIR}/../shared/data;FLEXVI_SOURCE=${PROJECT_SOURCE_DIR}")
endif()
