// What `safeprio model` prints: the model summary and, at a configuration,
// M, f and every link's origin and position Jacobian.
#pragma once

#include "safeprio/engine/model/robot_model.hpp"

#include <nlohmann/json.hpp>

#include <Eigen/Core>

#include <ostream>

namespace safeprio::engine {

/// Keys: dof, joint_names, M, bias, links → [{name, position, jacobian}], plus
/// the summary (total_mass_kg, bodies, limits, load_time_s, q, qd).
nlohmann::json model_report_json(const RobotModel& model, const Eigen::VectorXd& q,
                                 const Eigen::VectorXd& qd, const Eigen::Vector3d& gravity_mps2);

/// Human-readable summary and dynamics at (q, q̇).
void print_model_report(std::ostream& out, const RobotModel& model, const Eigen::VectorXd& q,
                        const Eigen::VectorXd& qd, const Eigen::Vector3d& gravity_mps2);

/// A joint origin farther than this from its parent link's collision shapes
/// is flagged by the check: joints sit inside or on the links they join, so
/// a larger gap means a mesh loaded in the wrong frame, unit or scale.
inline constexpr double kJointClearanceWarning_m = 0.05;

/// `safeprio model --check`: what loading merged, repaired and ignored, and
/// every joint origin's distance to its parent link's collision shapes
/// (model loaded with LoadOptions::check). Returns the number of joints
/// farther than kJointClearanceWarning_m.
int print_load_check(std::ostream& out, const RobotModel& model);

/// The load report as JSON: merged, repaired, ignored, clearances.
nlohmann::json load_report_json(const RobotModel& model);

}  // namespace safeprio::engine
