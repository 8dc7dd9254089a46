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
#include <utility>
#include <vector>

class btConvexShape;  // Bullet stays out of the headers: only sim/src includes it

namespace safeprio::engine {

struct DistanceResult {
  double distance_m = 0.0;                                    ///< signed
  Eigen::Vector3d on_robot_m = Eigen::Vector3d::Zero();       ///< witness point on the robot, world
  Eigen::Vector3d on_obstacle_m = Eigen::Vector3d::Zero();    ///< witness point on the obstacle, world
};

/// A sphere of `radius_m` (0: a point) centred at `center_m` against an obstacle.
DistanceResult sphere_distance(const Eigen::Vector3d& center_m, double radius_m, const Obstacle& obstacle);

/// The separating-axis candidates of a convex polytope (shape frame): its
/// unique face normals and edge directions, unit length. Empty for shapes
/// that are no polytope (spheres, cylinders).
struct PolytopeAxes {
  std::vector<Eigen::Vector3d> faces, edges;
  bool empty() const { return faces.empty(); }
};
PolytopeAxes polytope_axes(const CollisionShape& shape);
PolytopeAxes polytope_axes(const Obstacle& obstacle);

/// A Bullet convex shape with margin 0 built from a CollisionShape (shape frame).
std::unique_ptr<btConvexShape> make_bullet_shape(const CollisionShape& shape);
/// The same for an obstacle (boxes and spheres; planes have no convex shape: nullptr).
std::unique_ptr<btConvexShape> make_bullet_shape(const Obstacle& obstacle);

/// Signed distance between a convex shape at `shape_pose` (world) and an
/// obstacle; `obstacle_shape` is make_bullet_shape(obstacle) (unused for planes).
/// Penetration: Bullet's EPA is not reliable between polytopes with
/// parallel faces (it can report 0 or a fraction of the depth), so when both
/// are polytopes (`shape_axes`, `obstacle_axes` not empty) the depth is the
/// separating-axis minimum over face normals and edge cross products (exact
/// for convex polytopes); a sphere obstacle uses its centre's exact depth.
DistanceResult convex_distance(const btConvexShape& shape, const Pose& shape_pose,
                               const Obstacle& obstacle, const btConvexShape* obstacle_shape,
                               const PolytopeAxes* shape_axes = nullptr, const PolytopeAxes* obstacle_axes = nullptr);

/// Signed distance of two convex shapes placed in the world, with the
/// separating-axis depth for two polytopes in penetration (as above).
DistanceResult pair_distance(const btConvexShape& a, const Pose& pose_a, const PolytopeAxes* axes_a,
                             const btConvexShape& b, const Pose& pose_b, const PolytopeAxes* axes_b);

/// Signed distance between two sets of collision shapes (the closest pair),
/// each set placed by its body's pose in the world; +infinity when a set is
/// empty. Builds its Bullet shapes on every call: for setup, not per step.
DistanceResult shapes_distance(const std::vector<CollisionShape>& a, const Pose& pose_a,
                               const std::vector<CollisionShape>& b, const Pose& pose_b);

/// A capsule (the points within `radius_m` of the segment a–b) that holds a
/// collision shape, in the body frame: the segment runs along the shape
/// points' principal axis between their extreme projections, the radius is
/// their largest distance from that axis (for a sphere a = b, for a cylinder
/// its axis). Tighter than a sphere around an elongated link, and its
/// distance to another capsule is a closed form: a cheap lower bound of the
/// shapes' distance for culling (docs/GEOMETRY.md).
struct Capsule {
  Eigen::Vector3d a_m = Eigen::Vector3d::Zero(), b_m = Eigen::Vector3d::Zero();
  double radius_m = 0.0;
};
Capsule bounding_capsule_of(const CollisionShape& shape);

/// The distance between the segments p0–p1 and q0–q1 (either may be a point).
double segment_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q0,
                        const Eigen::Vector3d& q1);

/// A lower bound of the distance between two capsules placed in the world
/// (segment distance − both radii), minus a margin (1e-9 m + 1e-6 of the
/// value) that keeps it below the GJK figure of the shapes they hold.
double capsule_bound(const Capsule& a, const Pose& pose_a, const Capsule& b, const Pose& pose_b);

/// The smallest sphere centred at the midpoint of the shapes' bounding box
/// that holds them all (body frame): {centre, radius}; radius −1 when empty.
std::pair<Eigen::Vector3d, double> bounding_sphere_of(const std::vector<CollisionShape>& shapes);

}  // namespace safeprio::engine
