# safeprio::control — tasks, the Unified-Framework controller, soft priorities.
# Pure math on Eigen: it sees the world only through DynamicsView.
safeprio_add_library(control
  SOURCES src/dynamics_view.cpp
  PUBLIC_DEPS Eigen3::Eigen)
