# safeprio::engine — Bullet robots from URDF, distances, scenarios, rollouts,
# batch evaluation and the experiment driver. Sources: every src/*.cpp.
file(GLOB SAFEPRIO_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
safeprio_add_library(engine
  SOURCES ${SAFEPRIO_ENGINE_SOURCES}
  PUBLIC_DEPS safeprio::control safeprio::optimize Eigen3::Eigen nlohmann_json::nlohmann_json
              PkgConfig::BULLET
  PRIVATE_DEPS PkgConfig::URDFDOM assimp::assimp yaml-cpp TBB::tbb Threads::Threads)
