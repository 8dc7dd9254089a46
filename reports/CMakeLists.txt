# safeprio::reports — PNG figures of runs and benchmarks (OpenCV). Never simulates.
# src/plot: the drawing layer (axes, figures, text, colours, mesh rendering);
# src/data: readers of the run and benchmark files; src/figures: every figure
# and report.md, built from the two.
file(GLOB SAFEPRIO_REPORTS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/plot/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/data/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/figures/*.cpp)
set(SAFEPRIO_OPENCV_LIBS opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio)
if(TARGET opencv_freetype)
  list(APPEND SAFEPRIO_OPENCV_LIBS opencv_freetype)
  set(SAFEPRIO_HAVE_FREETYPE 1)
endif()
safeprio_add_library(reports
  SOURCES ${SAFEPRIO_REPORTS_SOURCES}
  PUBLIC_DEPS nlohmann_json::nlohmann_json Eigen3::Eigen
  PRIVATE_DEPS safeprio::optimize ${SAFEPRIO_OPENCV_LIBS} yaml-cpp PkgConfig::WEBPMUX)
if(TARGET safeprio_reports)
  target_include_directories(safeprio_reports SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_include_directories(safeprio_reports PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  if(SAFEPRIO_HAVE_FREETYPE)
    target_compile_definitions(safeprio_reports PRIVATE SAFEPRIO_HAVE_FREETYPE=1)
  endif()
endif()
# The filmstrip draws the robot's collision shapes from the engine's RobotModel.
if(TARGET safeprio_reports AND TARGET safeprio::engine)
  target_link_libraries(safeprio_reports PUBLIC safeprio::engine)
  target_compile_definitions(safeprio_reports PUBLIC SAFEPRIO_REPORTS_HAVE_ENGINE=1)
endif()
