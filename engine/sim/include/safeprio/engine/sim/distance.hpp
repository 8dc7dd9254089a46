// Closest points between the robot and obstacles.
//
// Points (with an optional radius) against obstacles use the exact formulas of
// obstacle.hpp. Convex shapes (link collision shapes) against boxes and
// spheres use Bullet's GJK, with EPA for penetration; against planes the
// exact support-point formula. All shapes have collision margin 0, so the
// distances are geometric. Negative distance = penetration depth.
#pragma once

#include "safeprio/engine/model/obstacle.hpp"
#include "safeprio/engine/model/robot_model.hpp"

#include <Eigen/Core>

#include <memory>

class btConvexShape;  // Bullet stays out of the headers: only sim/src includes it

namespace safeprio::engine {

struct DistanceResult {
  double distance_m = 0.0;                                    ///< signed
  Eigen::Vector3d on_robot_m = Eigen::Vector3d::Zero();       ///< witness point on the robot, world
  Eigen::Vector3d on_obstacle_m = Eigen::Vector3d::Zero();    ///< witness point on the obstacle, world
};

/// A sphere of `radius_m` (0: a point) centred at `center_m` against an obstacle.
DistanceResult sphere_distance(const Eigen::Vector3d& center_m, double radius_m, const Obstacle& obstacle);

/// A Bullet convex shape with margin 0 built from a CollisionShape (shape frame).
std::unique_ptr<btConvexShape> make_bullet_shape(const CollisionShape& shape);
/// The same for an obstacle (boxes and spheres; planes have no convex shape: nullptr).
std::unique_ptr<btConvexShape> make_bullet_shape(const Obstacle& obstacle);

/// Signed distance between a convex shape at `shape_pose` (world) and an
/// obstacle; `obstacle_shape` is make_bullet_shape(obstacle) (unused for planes).
DistanceResult convex_distance(const btConvexShape& shape, const Pose& shape_pose,
                               const Obstacle& obstacle, const btConvexShape* obstacle_shape);

}  // namespace safeprio::engine
