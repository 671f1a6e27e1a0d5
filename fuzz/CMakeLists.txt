# libFuzzer targets (scripts/fuzz.sh builds them with clang and
# -fsanitize=fuzzer-no-link,address,undefined on the whole library).
foreach(target pose_json pose_csv camera_yaml stereo_yaml pattern pairs_list point_csv cache_entry report)
  string(TOUPPER ${target} macro)
  add_executable(fuzz_${target} fuzz_targets.cc)
  target_compile_definitions(fuzz_${target} PRIVATE FLEXVI_FUZZ_${macro})
  target_link_libraries(fuzz_${target} PRIVATE flexvi_io flexvi_handeye flexvi_target flexvi_core)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  if(target STREQUAL "report")
    target_link_libraries(fuzz_${target} PRIVATE flexvi_report)
  endif()
  set_target_properties(fuzz_${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
endforeach()
