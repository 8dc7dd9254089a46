# engine/rollout — one episode: controller ↔ Bullet at the control step,
# constraint and fitness samples, the recorder.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
safeprio_add_library(engine_rollout
  SOURCES ${sources}
  PUBLIC_DEPS safeprio::engine_sim safeprio::engine_scenario safeprio::control)
