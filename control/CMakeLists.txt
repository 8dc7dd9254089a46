# safeprio::control — tasks, the Unified-Framework controller, soft priorities.
# Pure math on Eigen: it sees the world only through DynamicsView. Sources: src/*.cpp.
file(GLOB SAFEPRIO_CONTROL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
safeprio_add_library(control
  SOURCES ${SAFEPRIO_CONTROL_SOURCES}
  PUBLIC_DEPS Eigen3::Eigen)
