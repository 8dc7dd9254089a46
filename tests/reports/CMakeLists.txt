# Tests of safeprio::reports (file names mirror the sources; see safeprio_add_library_tests).
if(TARGET safeprio::reports)
  safeprio_add_library_tests(reports LIBS safeprio::reports nlohmann_json::nlohmann_json)
endif()
