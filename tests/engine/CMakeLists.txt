# Tests of safeprio::engine (file names mirror the sources; see safeprio_add_library_tests).
if(TARGET safeprio::engine)
  safeprio_add_library_tests(engine LIBS safeprio::engine nlohmann_json::nlohmann_json PkgConfig::BULLET)
endif()
