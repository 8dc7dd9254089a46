// A scenario resolved against its robot: the loaded RobotModel (with the
// scenario's named points), every name checked, and the constraint layout.
// Built once per run and shared read-only by all rollout workers.
#pragma once

#include "safeprio/engine/model/robot_model.hpp"
#include "safeprio/engine/scenario/constraint_layout.hpp"
#include "safeprio/engine/scenario/scenario.hpp"

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace safeprio::engine {

/// How load_scenario_robot finds the robot's files beyond the scenario.
struct RobotFiles {
  /// Collision geometry (meshes): the reports draw it, the rollouts do not need it.
  bool load_collision = false;
  /// package NAME → DIR from the command line, searched after the
  /// scenario's robot.packages and before the environment.
  std::map<std::string, std::string> packages;
};

/// The robot's files are not all on this machine (the URDF, a mesh, or a
/// package not found): load_scenario_robot's refusal when nothing it read was
/// wrong. A reader that only draws the robot may go on without it.
class RobotFilesMissing : public ScenarioError {
 public:
  using ScenarioError::ScenarioError;
};

/// The scenario's robot exactly as the rollouts use it: the URDF with the
/// scenario's joints and packages, its named points and its base pose
/// (robot.world_frame resolved at q0, see resolve_base). Throws ScenarioError
/// ("FILE:LINE: KEY.PATH: reason"), RobotFilesMissing when a file is absent.
RobotModel load_scenario_robot(const Scenario& scenario, const RobotFiles& files = {});

/// The pose of the root link in the world: robot.base · (pose of
/// robot.world_frame at q0 relative to the root)⁻¹; robot.base alone without
/// a world_frame. `robot` is the scenario's model with its base not yet set.
Pose resolve_base(const Scenario& scenario, const RobotModel& robot);

class ScenarioModel {
 public:
  /// Loads the URDF and checks joints, frames, check points, sizes and limits
  /// against it; throws ScenarioError ("FILE:LINE: KEY.PATH: reason"). The
  /// scenario() it keeps is resolved: robot.base is the root's pose in the
  /// world and robot.world_frame is empty, so that its to_yaml (config.yaml)
  /// parses back to the same robot placement.
  /// `with_geometry`: load the robot's collision shapes even when no
  /// constraint needs them (the audit; constraints on links always load them).
  explicit ScenarioModel(Scenario scenario, bool with_geometry = false);

  const Scenario& scenario() const { return scenario_; }
  const RobotModel& robot() const { return *robot_; }
  int dof() const { return robot_->dof(); }

  /// Limits actually used by the constraints (scenario overrides or URDF), dim dof.
  const Eigen::VectorXd& joint_lower() const { return joint_lower_; }
  const Eigen::VectorXd& joint_upper() const { return joint_upper_; }
  const Eigen::VectorXd& velocity_limits() const { return velocity_limits_; }
  const Eigen::VectorXd& torque_limits() const { return torque_limits_; }

  /// The constraint vector: names and per-sample values, in the order of
  /// RolloutResult::constraints (see constraint_layout.hpp).
  const ConstraintLayout& constraints() const { return *constraints_; }
  const std::vector<std::string>& constraint_names() const { return constraints_->names(); }
  int constraint_count() const { return constraints_->size(); }
  /// Unique check-point labels (a repeated name gets a _2, _3 suffix).
  const std::vector<std::string>& check_point_labels() const { return check_point_labels_; }
  /// Whether robot() has its collision shapes.
  bool has_geometry() const { return has_geometry_; }
  /// Link-geometry constraints (docs/GEOMETRY.md): the constrained bodies in
  /// the layout's order, their labels (the body's URDF link) and clearances.
  const std::vector<int>& link_bodies() const { return link_bodies_; }
  const std::vector<std::string>& link_labels() const { return link_labels_; }
  /// Moving bodies without collision shapes: no constraint can check them.
  const std::vector<std::string>& unchecked_links() const { return unchecked_links_; }
  /// Self-collision pairs (body indices) and their labels "<link>__<link>".
  const std::vector<std::pair<int, int>>& self_pairs() const { return self_pairs_; }
  const std::vector<std::string>& self_labels() const { return self_labels_; }
  /// The link whose axes a task frame has: the frame itself for a link, a
  /// named point's link for a point of robot.points.
  std::string link_of(const std::string& frame) const;

 private:
  Scenario scenario_;
  std::shared_ptr<RobotModel> robot_;
  Eigen::VectorXd joint_lower_, joint_upper_, velocity_limits_, torque_limits_;
  std::vector<std::string> check_point_labels_;
  bool has_geometry_ = false;
  std::vector<int> link_bodies_;
  std::vector<std::string> link_labels_, unchecked_links_, self_labels_;
  std::vector<std::pair<int, int>> self_pairs_;
  void resolve_geometry();
  std::optional<ConstraintLayout> constraints_;  // built last, from the limits above
};

}  // namespace safeprio::engine
