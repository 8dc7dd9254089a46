# Tests of safeprio::optimize (file names mirror the sources; see safeprio_add_library_tests).
if(TARGET safeprio::optimize)
  safeprio_add_library_tests(optimize LIBS safeprio::optimize nlohmann_json::nlohmann_json)
endif()
