# engine/sim — one Bullet multibody world per worker and the closest-point
# distances. The only layer that uses Bullet's dynamics and collision code.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
safeprio_add_library(engine_sim
  SOURCES ${sources}
  PUBLIC_DEPS safeprio::engine_model safeprio::control
  PRIVATE_DEPS PkgConfig::BULLET)
