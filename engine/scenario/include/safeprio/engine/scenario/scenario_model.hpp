// A scenario resolved against its robot: the loaded RobotModel (with the
// scenario's named points), every name checked, and the constraint layout.
// Built once per run and shared read-only by all rollout workers.
#pragma once

#include "safeprio/engine/model/robot_model.hpp"
#include "safeprio/engine/scenario/constraint_layout.hpp"
#include "safeprio/engine/scenario/scenario.hpp"

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace safeprio::engine {

class ScenarioModel {
 public:
  /// Loads the URDF and checks joints, frames, check points, sizes and limits
  /// against it; throws ScenarioError ("FILE: KEY.PATH: reason").
  explicit ScenarioModel(Scenario scenario);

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

 private:
  Scenario scenario_;
  std::shared_ptr<RobotModel> robot_;
  Eigen::VectorXd joint_lower_, joint_upper_, velocity_limits_, torque_limits_;
  std::vector<std::string> check_point_labels_;
  std::optional<ConstraintLayout> constraints_;  // built last, from the limits above
};

}  // namespace safeprio::engine
