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

}  // namespace safeprio::engine
