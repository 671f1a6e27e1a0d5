# docs/options.md must be what `flexvi options --markdown` prints (the option tables of
# src/flexvi/ops/): run as cmake -DFLEXVI=... -DPAGE=... -P options_page_test.cmake.
execute_process(COMMAND ${FLEXVI} options --markdown OUTPUT_VARIABLE printed RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "flexvi options --markdown failed (${rc})")
endif()
if(NOT EXISTS ${PAGE})
  message(FATAL_ERROR "${PAGE} is missing: write it with `flexvi options --markdown > docs/options.md`")
endif()
file(READ ${PAGE} committed)
if(NOT printed STREQUAL committed)
  message(FATAL_ERROR "${PAGE} differs from what the option tables print: regenerate it with "
                      "`build/bin/flexvi options --markdown > docs/options.md` and commit it")
endif()
message(STATUS "docs/options.md matches the option tables")
