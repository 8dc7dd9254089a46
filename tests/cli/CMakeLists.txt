# Smoke tests of the executable itself: exit codes of --help, --version, bad usage.
set(SAFEPRIO_EXE $<TARGET_FILE:safeprio>)
add_test(NAME cli.help COMMAND ${SAFEPRIO_EXE} --help)
add_test(NAME cli.version COMMAND ${SAFEPRIO_EXE} --version)
set_tests_properties(cli.version PROPERTIES PASS_REGULAR_EXPRESSION "safeprio ${PROJECT_VERSION}")
add_test(NAME cli.unknown_subcommand COMMAND ${CMAKE_COMMAND} -DEXE=${SAFEPRIO_EXE}
         -DARGS=no-such-command -DEXPECTED=2 -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
add_test(NAME cli.no_subcommand COMMAND ${CMAKE_COMMAND} -DEXE=${SAFEPRIO_EXE}
         -DARGS= -DEXPECTED=2 -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
set_tests_properties(cli.help cli.version cli.unknown_subcommand cli.no_subcommand PROPERTIES LABELS unit)

# The script that regenerates README.md's figures runs end to end on a tiny
# budget into a scratch directory (not the committed docs/figures).
add_test(NAME readme_figures COMMAND bash ${CMAKE_SOURCE_DIR}/docs/figures/make.sh --safeprio ${SAFEPRIO_EXE}
         --budget 3 --out ${CMAKE_CURRENT_BINARY_DIR}/readme_figures)
set_tests_properties(readme_figures PROPERTIES LABELS integration TIMEOUT 300)

# Integration tests that run the executable (its subcommands end to end).
if(TARGET safeprio::engine AND TARGET safeprio::reports)
  safeprio_add_library_tests(cli LIBS safeprio::engine safeprio::reports nlohmann_json::nlohmann_json
                             opencv_core opencv_imgproc opencv_imgcodecs yaml-cpp)
  if(TARGET cli_integration_tests)
    target_include_directories(cli_integration_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  endif()
endif()

# The bad-input corpus alone, for the ASan + UBSan stages (.ci/run, ci/nightly.sh).
if(TARGET safeprio)
  safeprio_add_sanitizer_tests(sanitize_corpus_tests EXE SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/bad_input_corpus_itest.cpp
                               LIBS nlohmann_json::nlohmann_json)
endif()
