# Tests of safeprio::control (file names mirror the sources; see safeprio_add_library_tests).
if(TARGET safeprio::control)
  safeprio_add_library_tests(control LIBS safeprio::control nlohmann_json::nlohmann_json)
endif()
