// What the filmstrip needs to know about a robot: its collision meshes placed
// at a joint configuration. The engine's RobotModel provides one; reports
// itself never simulates or computes dynamics.
#pragma once

#include "safeprio/reports/mesh_render.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>

#include <string>
#include <vector>

namespace safeprio::reports {

class RobotGeometry {
 public:
  virtual ~RobotGeometry() = default;
  /// Joint order of q in meshes(); matched by name to best_rollout.csv's q_<joint>.
  virtual std::vector<std::string> joint_names() const = 0;
  /// Every collision mesh in world coordinates at q (rad / m), the root link
  /// at the robot's base pose. The meshes referenced must outlive this object.
  virtual std::vector<PlacedMesh> meshes(const Eigen::VectorXd& q) const = 0;
  /// The same with the root link at `base` in the world (a floating base's
  /// recorded pose).
  virtual std::vector<PlacedMesh> meshes_at(const Eigen::VectorXd& q, const Eigen::Isometry3d& base) const = 0;
  /// World pose of link `name` at q with the root link at `base`; nullopt
  /// when the robot has no such link.
  virtual std::optional<Eigen::Isometry3d> link_pose(const std::string& name, const Eigen::VectorXd& q,
                                                     const Eigen::Isometry3d& base) const = 0;
};

}  // namespace safeprio::reports
