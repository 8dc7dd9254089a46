# engine/experiment — an optimization run: the driver (optimizer × evaluator ×
# repetitions), the run directory, progress, checkpoints, regression baselines.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
safeprio_add_library(engine_experiment
  SOURCES ${sources}
  PUBLIC_DEPS safeprio::engine_batch safeprio::engine_scenario safeprio::optimize
  PRIVATE_DEPS TBB::tbb Threads::Threads)
