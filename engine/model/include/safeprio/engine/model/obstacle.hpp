// Static obstacles and exact signed distances from points to them.
#pragma once

#include "safeprio/engine/model/robot_model.hpp"

#include <Eigen/Core>

#include <string>

namespace safeprio::engine {

enum class ObstacleType { kBox, kSphere, kPlane };

struct Obstacle {
  std::string name;
  ObstacleType type = ObstacleType::kBox;
  Pose pose;  ///< box/sphere centre and orientation in the world
  Eigen::Vector3d half_extents_m = Eigen::Vector3d::Zero();  ///< box
  double radius_m = 0.0;                                     ///< sphere
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();         ///< plane: {x : normal·x = offset_m}, free side normal·x > offset
  double offset_m = 0.0;

  static Obstacle box(std::string name, const Pose& pose, const Eigen::Vector3d& half_extents_m);
  static Obstacle sphere(std::string name, const Eigen::Vector3d& center_m, double radius_m);
  /// Half-space below the plane is solid; `normal` need not be unit.
  static Obstacle plane(std::string name, const Eigen::Vector3d& normal, double offset_m);
};

/// Signed distance from a point to the obstacle's surface (negative inside)
/// and the closest surface point, both exact.
double signed_distance(const Obstacle& obstacle, const Eigen::Vector3d& point_m,
                       Eigen::Vector3d* surface_point_m = nullptr);

}  // namespace safeprio::engine
