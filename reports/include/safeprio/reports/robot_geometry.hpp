// What the filmstrip needs to know about a robot: its collision meshes placed
// at a joint configuration. The engine's RobotModel provides one; reports
// itself never simulates or computes dynamics.
#pragma once

#include "safeprio/reports/mesh_render.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace safeprio::reports {

class RobotGeometry {
 public:
  virtual ~RobotGeometry() = default;
  /// Joint order of q in meshes(); matched by name to best_rollout.csv's q_<joint>.
  virtual std::vector<std::string> joint_names() const = 0;
  /// Every collision mesh in world coordinates at q (rad / m). The meshes
  /// referenced must outlive this object.
  virtual std::vector<PlacedMesh> meshes(const Eigen::VectorXd& q) const = 0;
};

}  // namespace safeprio::reports
