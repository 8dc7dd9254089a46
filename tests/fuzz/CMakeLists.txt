# libFuzzer targets (SAFEPRIO_FUZZ=ON, clang; docs/RELIABILITY.md): one per
# reader of untrusted files, each with a seed corpus in corpus/<target>/.
#   build/bin/fuzz_scenario -max_total_time=60 tests/fuzz/corpus/scenario
# The ctest fuzz.<target>.seeds runs each target once over its seed corpus
# (fast, label unit): the seeds load without a finding.
set(SAFEPRIO_FUZZ_TARGETS
    scenario engine_scenario
    urdf engine_model
    mesh engine_model
    checkpoint engine_experiment
    baseline engine_experiment)
list(LENGTH SAFEPRIO_FUZZ_TARGETS count)
math(EXPR last "${count} - 1")
foreach(i RANGE 0 ${last} 2)
  math(EXPR j "${i} + 1")
  list(GET SAFEPRIO_FUZZ_TARGETS ${i} name)
  list(GET SAFEPRIO_FUZZ_TARGETS ${j} lib)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE safeprio::warnings safeprio::${lib} nlohmann_json::nlohmann_json)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${name} PRIVATE SAFEPRIO_FUZZ_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}")
  set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  add_test(NAME fuzz.${name}.seeds COMMAND fuzz_${name} -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set_tests_properties(fuzz.${name}.seeds PROPERTIES LABELS unit TIMEOUT 300)
endforeach()
