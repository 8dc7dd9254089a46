# safeprio::optimize — constrained black-box optimizers and analytic benchmarks.
# Knows nothing of robots. Sources: every src/*.cpp.
file(GLOB SAFEPRIO_OPTIMIZE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
safeprio_add_library(optimize
  SOURCES ${SAFEPRIO_OPTIMIZE_SOURCES}
  PUBLIC_DEPS Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE_DEPS NLopt::nlopt TBB::tbb)
