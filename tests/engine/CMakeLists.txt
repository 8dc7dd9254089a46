# Tests of safeprio::engine (file names mirror the sources; see safeprio_add_library_tests).
if(TARGET safeprio::engine)
  safeprio_add_library_tests(engine LIBS safeprio::engine nlohmann_json::nlohmann_json PkgConfig::BULLET)
endif()

# The tests that run threads (TBB batches, the MPI slot queue, parallel
# repetitions, interrupts), for the TSan stage (ci/nightly.sh).
if(TARGET safeprio::engine)
  safeprio_add_sanitizer_tests(sanitize_thread_tests
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/batch/batch_evaluator_test.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/batch/mpi_queue_test.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/batch/mpi_run_test.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/batch/robust_evaluation_test.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/experiment/experiment_test.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/experiment/interrupt_scope_test.cpp
            ${CMAKE_SOURCE_DIR}/tests/optimize/benchmark_suite_test.cpp
    LIBS safeprio::engine nlohmann_json::nlohmann_json PkgConfig::BULLET)
endif()
