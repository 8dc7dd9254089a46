#include "safeprio/engine/sim/distance.hpp"

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btConvexHullShape.h>
#include <BulletCollision/CollisionShapes/btCylinderShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletCollision/NarrowPhaseCollision/btGjkEpaPenetrationDepthSolver.h>
#include <BulletCollision/NarrowPhaseCollision/btGjkPairDetector.h>
#include <BulletCollision/NarrowPhaseCollision/btPointCollector.h>
#include <BulletCollision/NarrowPhaseCollision/btVoronoiSimplexSolver.h>
#include <LinearMath/btConvexHullComputer.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <limits>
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

namespace {

void add_unique(std::vector<Eigen::Vector3d>& axes, Eigen::Vector3d v, bool sign_matters) {
  const double n = v.norm();
  if (!(n > 1e-12)) return;
  v /= n;
  for (const auto& a : axes)
    if ((a - v).norm() < 1e-9 || (!sign_matters && (a + v).norm() < 1e-9)) return;
  axes.push_back(v);
}

PolytopeAxes box_axes(const Eigen::Matrix3d& rotation) {
  PolytopeAxes out;
  for (int k = 0; k < 3; ++k) {
    out.faces.push_back(rotation.col(k));
    out.edges.push_back(rotation.col(k));
  }
  return out;
}

// The world support point of a shape along world direction n.
Eigen::Vector3d support(const btConvexShape& shape, const Pose& pose, const Eigen::Vector3d& n) {
  return pose.apply(from_bt(shape.localGetSupportingVertex(to_bt(Eigen::Vector3d(pose.rotation.transpose() * n)))));
}

// −(penetration depth) of two overlapping polytopes: the smallest overlap of
// their projections over the separating-axis candidates.
double sat_signed_depth(const btConvexShape& a, const Pose& pa, const PolytopeAxes& xa, const btConvexShape& b,
                        const Pose& pb, const PolytopeAxes& xb) {
  double depth = std::numeric_limits<double>::infinity();
  auto test = [&](const Eigen::Vector3d& n) {
    const double a_max = support(a, pa, n).dot(n), a_min = support(a, pa, -n).dot(n);
    const double b_max = support(b, pb, n).dot(n), b_min = support(b, pb, -n).dot(n);
    depth = std::min(depth, std::min(a_max - b_min, b_max - a_min));
  };
  for (const auto& f : xa.faces) test(pa.rotation * f);
  for (const auto& f : xb.faces) test(pb.rotation * f);
  for (const auto& ea : xa.edges)
    for (const auto& eb : xb.edges) {
      const Eigen::Vector3d n = (pa.rotation * ea).cross(pb.rotation * eb);
      if (n.norm() > 1e-9) test(n.normalized());
    }
  return -std::max(depth, 0.0);
}

}  // namespace

PolytopeAxes polytope_axes(const CollisionShape& shape) {
  PolytopeAxes out;
  if (shape.type == ShapeType::kBox) return box_axes(Eigen::Matrix3d::Identity());
  if (shape.type != ShapeType::kConvexHull || shape.vertices_m.size() < 4) return out;
  std::vector<double> coords;
  for (const auto& v : shape.vertices_m) coords.insert(coords.end(), {v.x(), v.y(), v.z()});
  btConvexHullComputer hull;
  hull.compute(coords.data(), 3 * static_cast<int>(sizeof(double)), static_cast<int>(shape.vertices_m.size()), 0.0, 0.0);
  auto vertex = [&](int i) { return from_bt(hull.vertices[i]); };
  for (int f = 0; f < hull.faces.size(); ++f) {
    const btConvexHullComputer::Edge* e = &hull.edges[hull.faces[f]];
    const Eigen::Vector3d p0 = vertex(e->getSourceVertex()), p1 = vertex(e->getTargetVertex());
    const Eigen::Vector3d p2 = vertex(e->getNextEdgeOfFace()->getTargetVertex());
    add_unique(out.faces, (p1 - p0).cross(p2 - p1), true);
  }
  for (int k = 0; k < hull.edges.size(); ++k)
    add_unique(out.edges, vertex(hull.edges[k].getTargetVertex()) - vertex(hull.edges[k].getSourceVertex()), false);
  if (out.faces.size() < 4) return PolytopeAxes{};  // flat: not a solid polytope
  return out;
}

PolytopeAxes polytope_axes(const Obstacle& obstacle) {
  if (obstacle.type == ObstacleType::kBox) return box_axes(Eigen::Matrix3d::Identity());
  return {};
}

DistanceResult pair_distance(const btConvexShape& a, const Pose& pose_a, const PolytopeAxes* axes_a,
                             const btConvexShape& b, const Pose& pose_b, const PolytopeAxes* axes_b) {
  DistanceResult result = gjk_distance(a, pose_a, b, pose_b);
  if (result.distance_m < 1e-9 && axes_a && axes_b && !axes_a->empty() && !axes_b->empty()) {
    result.distance_m = std::min(result.distance_m, 0.0);
    result.distance_m = std::min(result.distance_m, sat_signed_depth(a, pose_a, *axes_a, b, pose_b, *axes_b));
  }
  return result;
}

DistanceResult convex_distance(const btConvexShape& shape, const Pose& shape_pose, const Obstacle& obstacle,
                               const btConvexShape* obstacle_shape, const PolytopeAxes* shape_axes,
                               const PolytopeAxes* obstacle_axes) {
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
  if (obstacle.type == ObstacleType::kSphere && shape_axes && !shape_axes->empty()) {
    // The exact signed distance of the centre to the polytope, minus the radius.
    const btSphereShape point(0.0);
    const Pose center{Eigen::Matrix3d::Identity(), obstacle.pose.translation_m};
    DistanceResult result = gjk_distance(shape, shape_pose, point, center);
    if (result.distance_m < 1e-9) {
      // The centre is inside: its depth is its distance to the nearest face plane.
      double depth = std::numeric_limits<double>::infinity();
      for (const auto& f : shape_axes->faces) {
        const Eigen::Vector3d n = shape_pose.rotation * f;
        depth = std::min(depth, support(shape, shape_pose, n).dot(n) - n.dot(center.translation_m));
      }
      result.distance_m = std::min(result.distance_m, -std::max(depth, 0.0));
    }
    result.distance_m -= obstacle.radius_m;
    return result;
  }
  return pair_distance(shape, shape_pose, shape_axes, *obstacle_shape, obstacle.pose, obstacle_axes);
}

DistanceResult shapes_distance(const std::vector<CollisionShape>& a, const Pose& pose_a,
                               const std::vector<CollisionShape>& b, const Pose& pose_b) {
  DistanceResult best;
  best.distance_m = std::numeric_limits<double>::infinity();
  std::vector<std::unique_ptr<btConvexShape>> shapes_b;
  for (const auto& shape : b) shapes_b.push_back(make_bullet_shape(shape));
  for (const auto& shape_a : a) {
    const auto bullet_a = make_bullet_shape(shape_a);
    const PolytopeAxes axes_a = polytope_axes(shape_a);
    for (std::size_t j = 0; j < b.size(); ++j) {
      const PolytopeAxes axes_b = polytope_axes(b[j]);
      const DistanceResult d =
          pair_distance(*bullet_a, pose_a * shape_a.pose, &axes_a, *shapes_b[j], pose_b * b[j].pose, &axes_b);
      if (d.distance_m < best.distance_m) best = d;
    }
  }
  return best;
}

std::pair<Eigen::Vector3d, double> bounding_sphere_of(const std::vector<CollisionShape>& shapes) {
  // Points (body frame) with a padding radius each: every shape lies in the
  // union of the balls around its points.
  std::vector<std::pair<Eigen::Vector3d, double>> points;
  for (const auto& shape : shapes) {
    auto corners = [&](const Eigen::Vector3d& half) {
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3d sign((k & 1) ? 1.0 : -1.0, (k & 2) ? 1.0 : -1.0, (k & 4) ? 1.0 : -1.0);
        points.emplace_back(shape.pose.apply(sign.cwiseProduct(half)), 0.0);
      }
    };
    switch (shape.type) {
      case ShapeType::kBox: corners(shape.half_extents_m); break;
      case ShapeType::kCylinder: corners(Eigen::Vector3d(shape.radius_m, shape.radius_m, 0.5 * shape.length_m)); break;
      case ShapeType::kSphere: points.emplace_back(shape.pose.translation_m, shape.radius_m); break;
      case ShapeType::kConvexHull:
        for (const auto& v : shape.vertices_m) points.emplace_back(shape.pose.apply(v), 0.0);
        break;
    }
  }
  if (points.empty()) return {Eigen::Vector3d::Zero(), -1.0};
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (const auto& [p, pad] : points) {
    lo = lo.cwiseMin(p - Eigen::Vector3d::Constant(pad));
    hi = hi.cwiseMax(p + Eigen::Vector3d::Constant(pad));
  }
  const Eigen::Vector3d center = 0.5 * (lo + hi);
  double radius = 0.0;
  for (const auto& [p, pad] : points) radius = std::max(radius, (p - center).norm() + pad);
  // A relative 1e-9 (and 1 nm) pad keeps the bound conservative under rounding.
  return {center, radius * (1.0 + 1e-9) + 1e-9};
}

}  // namespace safeprio::engine

namespace safeprio::engine {

Capsule bounding_capsule_of(const CollisionShape& shape) {
  Capsule out;
  std::vector<Eigen::Vector3d> points;  // shape frame
  auto corners = [&](const Eigen::Vector3d& half) {
    for (int k = 0; k < 8; ++k)
      points.push_back(Eigen::Vector3d((k & 1) ? 1.0 : -1.0, (k & 2) ? 1.0 : -1.0, (k & 4) ? 1.0 : -1.0).cwiseProduct(half));
  };
  switch (shape.type) {
    case ShapeType::kSphere:
      out.a_m = out.b_m = shape.pose.translation_m;
      out.radius_m = shape.radius_m;
      return out;
    case ShapeType::kCylinder:
      out.a_m = shape.pose.apply(Eigen::Vector3d(0.0, 0.0, -0.5 * shape.length_m));
      out.b_m = shape.pose.apply(Eigen::Vector3d(0.0, 0.0, 0.5 * shape.length_m));
      out.radius_m = shape.radius_m;
      return out;
    case ShapeType::kBox: corners(shape.half_extents_m); break;
    case ShapeType::kConvexHull: points = shape.vertices_m; break;
  }
  if (points.empty()) return out;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& p : points) scatter += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(scatter);
  const Eigen::Vector3d axis = eigen.eigenvectors().col(2);  // the largest eigenvalue's
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, radius = 0.0;
  for (const auto& p : points) {
    const double t = axis.dot(p - mean);
    lo = std::min(lo, t);
    hi = std::max(hi, t);
    radius = std::max(radius, (p - mean - t * axis).norm());
  }
  // Every point projects inside [lo, hi], so its distance to the segment is
  // its distance to the axis; the hull of the points lies in the capsule.
  out.a_m = shape.pose.apply(mean + lo * axis);
  out.b_m = shape.pose.apply(mean + hi * axis);
  out.radius_m = radius;
  return out;
}

double segment_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q0,
                        const Eigen::Vector3d& q1) {
  // Minimise |p0 + s d1 − q0 − t d2| over s, t ∈ [0, 1] (the convex
  // quadratic's minimum on the unit square: interior, else an edge).
  const Eigen::Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  auto clamp01 = [](double x) { return std::min(1.0, std::max(0.0, x)); };
  double s = 0.0, t = 0.0;
  if (a <= 0.0 && e <= 0.0) return r.norm();
  if (a <= 0.0) {
    t = clamp01(f / e);
  } else {
    const double c = d1.dot(r);
    if (e <= 0.0) {
      s = clamp01(-c / a);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 0.0 ? clamp01((b * f - c * e) / denom) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = clamp01(-c / a);
      } else if (t > 1.0) {
        t = 1.0;
        s = clamp01((b - c) / a);
      }
    }
  }
  return (p0 + s * d1 - q0 - t * d2).norm();
}

double capsule_bound(const Capsule& a, const Pose& pose_a, const Capsule& b, const Pose& pose_b) {
  const double d = segment_distance(pose_a.apply(a.a_m), pose_a.apply(a.b_m), pose_b.apply(b.a_m), pose_b.apply(b.b_m)) -
                   a.radius_m - b.radius_m;
  return d - 1e-9 - 1e-6 * std::abs(d);
}

}  // namespace safeprio::engine
