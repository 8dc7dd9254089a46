# engine/scenario — the scenario file: parse (yaml-cpp), emit, resolve against
# the robot (names, limits, the constraint layout; engine/sim's shape
# distances find the self-collision pairs in contact at q0).
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
safeprio_add_library(engine_scenario
  SOURCES ${sources}
  PUBLIC_DEPS safeprio::engine_model safeprio::control safeprio::optimize
  PRIVATE_DEPS yaml-cpp safeprio::engine_sim)
