# engine/model — the robot: URDF loading (urdfdom), meshes and convex hulls
# (assimp; Bullet's LinearMath hull computer), obstacles, rigid-body dynamics
# (CRBA, RNEA), the `safeprio model` summary. Immutable once loaded.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
safeprio_add_library(engine_model
  SOURCES ${sources}
  PUBLIC_DEPS Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE_DEPS safeprio::optimize PkgConfig::URDFDOM assimp::assimp PkgConfig::BULLET)
