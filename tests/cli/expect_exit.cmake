# Runs EXE with the ;-separated ARGS and fails unless its exit code is EXPECTED.
separate_arguments(arg_list UNIX_COMMAND "${ARGS}")
execute_process(COMMAND ${EXE} ${arg_list} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL EXPECTED)
  message(FATAL_ERROR "expected exit code ${EXPECTED}, got ${rc}\nstdout:\n${out}\nstderr:\n${err}")
endif()
if(DEFINED EXPECT_STDERR AND NOT err MATCHES "${EXPECT_STDERR}")
  message(FATAL_ERROR "stderr does not match '${EXPECT_STDERR}':\n${err}")
endif()
