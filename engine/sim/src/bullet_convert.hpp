// Eigen ↔ Bullet conversions (Bullet is built in double precision).
#pragma once

#include "safeprio/engine/sim/distance.hpp"
#include "safeprio/engine/model/robot_model.hpp"

#include <BulletCollision/CollisionShapes/btConvexShape.h>
#include <LinearMath/btMatrix3x3.h>
#include <LinearMath/btTransform.h>
#include <LinearMath/btVector3.h>

namespace safeprio::engine {

inline btVector3 to_bt(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
inline Eigen::Vector3d from_bt(const btVector3& v) { return {v.x(), v.y(), v.z()}; }

inline btMatrix3x3 to_bt(const Eigen::Matrix3d& m) {
  return {m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1), m(1, 2), m(2, 0), m(2, 1), m(2, 2)};
}
inline Eigen::Matrix3d from_bt(const btMatrix3x3& m) {
  Eigen::Matrix3d out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out(r, c) = m[r][c];
  }
  return out;
}

inline btTransform to_bt(const Pose& pose) { return btTransform(to_bt(pose.rotation), to_bt(pose.translation_m)); }

/// Signed GJK/EPA distance between two convex shapes placed in the world.
DistanceResult gjk_distance(const btConvexShape& a, const Pose& pose_a, const btConvexShape& b, const Pose& pose_b);

}  // namespace safeprio::engine
