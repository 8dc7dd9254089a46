# engine/batch — many rollouts: the thread pool (oneTBB), the candidate queue,
# the MPI backend.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
safeprio_add_library(engine_batch
  SOURCES ${sources}
  PUBLIC_DEPS safeprio::engine_rollout safeprio::optimize
  PRIVATE_DEPS TBB::tbb Threads::Threads)
if(SAFEPRIO_HAVE_MPI)
  target_link_libraries(safeprio_engine_batch PRIVATE MPI::MPI_CXX)
  target_compile_definitions(safeprio_engine_batch PRIVATE SAFEPRIO_HAVE_MPI=1)
endif()
