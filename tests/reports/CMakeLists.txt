# Tests of safeprio::reports (file names mirror the sources; see safeprio_add_library_tests).
# The tests decode the PNGs they render, so they link OpenCV's codecs themselves.
if(TARGET safeprio::reports)
  safeprio_add_library_tests(reports LIBS safeprio::reports nlohmann_json::nlohmann_json
                             opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio PkgConfig::WEBPDEMUX)
  if(TARGET reports_unit_tests AND TARGET opencv_freetype AND EXISTS /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf)
    target_compile_definitions(reports_unit_tests PRIVATE SAFEPRIO_TEST_EXPECT_FREETYPE=1)
  endif()
endif()
