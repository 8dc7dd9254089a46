#include "safeprio/engine/model/obstacle.hpp"

#include <cmath>
#include <stdexcept>

namespace safeprio::engine {

Obstacle Obstacle::box(std::string name, const Pose& pose, const Eigen::Vector3d& half_extents_m) {
  if (!(half_extents_m.array() > 0.0).all() || !half_extents_m.allFinite()) {
    throw std::invalid_argument("obstacle '" + name + "': box half extents must be positive and finite");
  }
  Obstacle o;
  o.name = std::move(name);
  o.type = ObstacleType::kBox;
  o.pose = pose;
  o.half_extents_m = half_extents_m;
  return o;
}

Obstacle Obstacle::sphere(std::string name, const Eigen::Vector3d& center_m, double radius_m) {
  if (!(radius_m > 0.0) || !std::isfinite(radius_m) || !center_m.allFinite()) {
    throw std::invalid_argument("obstacle '" + name + "': sphere radius must be positive and finite");
  }
  Obstacle o;
  o.name = std::move(name);
  o.type = ObstacleType::kSphere;
  o.pose.translation_m = center_m;
  o.radius_m = radius_m;
  return o;
}

Obstacle Obstacle::plane(std::string name, const Eigen::Vector3d& normal, double offset_m) {
  const double length = normal.norm();
  if (!(length > 0.0) || !std::isfinite(length) || !std::isfinite(offset_m)) {
    throw std::invalid_argument("obstacle '" + name + "': plane normal must be non-zero and finite");
  }
  Obstacle o;
  o.name = std::move(name);
  o.type = ObstacleType::kPlane;
  o.normal = normal / length;
  o.offset_m = offset_m / length;
  return o;
}

double signed_distance(const Obstacle& obstacle, const Eigen::Vector3d& point_m, Eigen::Vector3d* surface_point_m) {
  switch (obstacle.type) {
    case ObstacleType::kBox: {
      const Eigen::Vector3d local = obstacle.pose.rotation.transpose() * (point_m - obstacle.pose.translation_m);
      const Eigen::Vector3d& h = obstacle.half_extents_m;
      const Eigen::Vector3d excess = local.cwiseAbs() - h;
      Eigen::Vector3d closest;
      double distance;
      if ((excess.array() > 0.0).any()) {
        closest = local.cwiseMax(-h).cwiseMin(h);
        distance = (local - closest).norm();
      } else {
        // Inside: the nearest face is the one with the largest (least negative) excess.
        Eigen::Index axis = 0;
        distance = excess.maxCoeff(&axis);
        closest = local;
        closest[axis] = std::copysign(h[axis], local[axis]);
      }
      if (surface_point_m != nullptr) *surface_point_m = obstacle.pose.apply(closest);
      return distance;
    }
    case ObstacleType::kSphere: {
      const Eigen::Vector3d offset = point_m - obstacle.pose.translation_m;
      const double norm = offset.norm();
      if (surface_point_m != nullptr) {
        const Eigen::Vector3d direction = norm > 0.0 ? Eigen::Vector3d(offset / norm) : Eigen::Vector3d::UnitZ();
        *surface_point_m = obstacle.pose.translation_m + obstacle.radius_m * direction;
      }
      return norm - obstacle.radius_m;
    }
    case ObstacleType::kPlane: {
      const double distance = obstacle.normal.dot(point_m) - obstacle.offset_m;
      if (surface_point_m != nullptr) *surface_point_m = point_m - distance * obstacle.normal;
      return distance;
    }
  }
  return 0.0;
}

}  // namespace safeprio::engine
