#include "safeprio/engine/sim/distance.hpp"

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btConvexHullShape.h>
#include <BulletCollision/CollisionShapes/btCylinderShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletCollision/NarrowPhaseCollision/btGjkEpaPenetrationDepthSolver.h>
#include <BulletCollision/NarrowPhaseCollision/btGjkPairDetector.h>
#include <BulletCollision/NarrowPhaseCollision/btPointCollector.h>
#include <BulletCollision/NarrowPhaseCollision/btVoronoiSimplexSolver.h>

#include <stdexcept>

#include "bullet_convert.hpp"

namespace safeprio::engine {

DistanceResult sphere_distance(const Eigen::Vector3d& center_m, double radius_m, const Obstacle& obstacle) {
  DistanceResult result;
  const double to_center = signed_distance(obstacle, center_m, &result.on_obstacle_m);
  result.distance_m = to_center - radius_m;
  // The surface normal at the closest point is the gradient of the signed
  // distance, (center − surface) / d, whatever the sign of d.
  if (to_center != 0.0) {
    result.on_robot_m = center_m - radius_m * (center_m - result.on_obstacle_m) / to_center;
  } else {
    result.on_robot_m = center_m;
  }
  return result;
}

std::unique_ptr<btConvexShape> make_bullet_shape(const CollisionShape& shape) {
  std::unique_ptr<btConvexShape> out;
  switch (shape.type) {
    case ShapeType::kBox:
      out = std::make_unique<btBoxShape>(to_bt(shape.half_extents_m));
      break;
    case ShapeType::kSphere:
      return std::make_unique<btSphereShape>(shape.radius_m);  // its margin is its radius
    case ShapeType::kCylinder:
      out = std::make_unique<btCylinderShapeZ>(btVector3(shape.radius_m, shape.radius_m, 0.5 * shape.length_m));
      break;
    case ShapeType::kConvexHull: {
      auto hull = std::make_unique<btConvexHullShape>();
      for (const auto& v : shape.vertices_m) hull->addPoint(to_bt(v), false);
      hull->recalcLocalAabb();
      out = std::move(hull);
      break;
    }
  }
  // Bullet's default margin (0.04 m) would shrink every reported distance.
  out->setMargin(0.0);
  return out;
}

std::unique_ptr<btConvexShape> make_bullet_shape(const Obstacle& obstacle) {
  switch (obstacle.type) {
    case ObstacleType::kBox: {
      auto box = std::make_unique<btBoxShape>(to_bt(obstacle.half_extents_m));
      box->setMargin(0.0);
      return box;
    }
    case ObstacleType::kSphere:
      return std::make_unique<btSphereShape>(obstacle.radius_m);
    case ObstacleType::kPlane:
      return nullptr;
  }
  return nullptr;
}

DistanceResult gjk_distance(const btConvexShape& a, const Pose& pose_a, const btConvexShape& b, const Pose& pose_b) {
  btVoronoiSimplexSolver simplex;
  btGjkEpaPenetrationDepthSolver epa;
  btGjkPairDetector detector(&a, &b, &simplex, &epa);
  btGjkPairDetector::ClosestPointInput input;
  input.m_transformA = to_bt(pose_a);
  input.m_transformB = to_bt(pose_b);
  btPointCollector collector;
  detector.getClosestPoints(input, collector, nullptr);
  DistanceResult result;
  if (!collector.m_hasResult) {
    throw std::runtime_error("GJK/EPA found no closest points (degenerate shapes)");
  }
  result.distance_m = collector.m_distance;
  result.on_obstacle_m = from_bt(collector.m_pointInWorld);
  result.on_robot_m = from_bt(collector.m_pointInWorld + collector.m_normalOnBInWorld * collector.m_distance);
  return result;
}

DistanceResult convex_distance(const btConvexShape& shape, const Pose& shape_pose, const Obstacle& obstacle,
                               const btConvexShape* obstacle_shape) {
  if (obstacle.type == ObstacleType::kPlane) {
    // The deepest point of the shape below the plane is its support point along −n.
    const Eigen::Vector3d local_direction = shape_pose.rotation.transpose() * (-obstacle.normal);
    const Eigen::Vector3d support =
        shape_pose.apply(from_bt(shape.localGetSupportingVertex(to_bt(local_direction))));
    DistanceResult result;
    result.distance_m = obstacle.normal.dot(support) - obstacle.offset_m;
    result.on_robot_m = support;
    result.on_obstacle_m = support - result.distance_m * obstacle.normal;
    return result;
  }
  return gjk_distance(shape, shape_pose, *obstacle_shape, obstacle.pose);
}

}  // namespace safeprio::engine
