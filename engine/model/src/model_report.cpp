#include "safeprio/engine/model/model_report.hpp"

#include "safeprio/engine/model/rigid_body_dynamics.hpp"
#include "safeprio/optimize/json_number.hpp"

#include <algorithm>
#include <iomanip>

namespace safeprio::engine {
namespace {

using optimize::numbers_or_null;

nlohmann::json matrix_json(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) rows.push_back(numbers_or_null(m.row(r).transpose()));
  return rows;
}

struct Evaluated {
  Eigen::MatrixXd mass;
  Eigen::VectorXd bias;
  DynamicsWorkspace ws;
};

Evaluated evaluate(const RobotModel& model, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                   const Eigen::Vector3d& gravity) {
  Evaluated out{Eigen::MatrixXd(model.dof(), model.dof()), Eigen::VectorXd(model.dof()), DynamicsWorkspace(model)};
  forward_kinematics(model, out.ws, q, qd);
  mass_matrix(model, out.ws, out.mass);
  bias_forces(model, out.ws, gravity, out.bias);
  return out;
}

void link_kinematics(const RobotModel& model, const DynamicsWorkspace& ws, const LinkFrame& link,
                     Eigen::Vector3d& position, Eigen::Matrix<double, 3, Eigen::Dynamic>& jacobian) {
  Eigen::Vector3d velocity, jdot_qdot;
  point_kinematics(model, ws, BodyPoint{link.body, link.in_body.translation_m}, position, velocity, jacobian,
                   jdot_qdot);
}

std::size_t hull_vertices(const std::vector<CollisionShape>& shapes) {
  std::size_t total = 0;
  for (const auto& s : shapes) total += s.vertices_m.size();
  return total;
}

}  // namespace

nlohmann::json model_report_json(const RobotModel& model, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                                 const Eigen::Vector3d& gravity_mps2) {
  const Evaluated e = evaluate(model, q, qd, gravity_mps2);
  nlohmann::json out;
  out["name"] = model.name();
  out["source"] = model.source_file();
  out["dof"] = model.dof();
  out["joint_names"] = model.joint_names();
  out["total_mass_kg"] = model.total_mass_kg();
  out["load_time_s"] = model.load_time_s();
  out["q"] = numbers_or_null(q);
  out["qd"] = numbers_or_null(qd);
  out["gravity_mps2"] = numbers_or_null(gravity_mps2);
  out["M"] = matrix_json(e.mass);
  out["bias"] = numbers_or_null(e.bias);
  nlohmann::json joints = nlohmann::json::array();
  for (const auto& body : model.bodies()) {
    joints.push_back({{"name", body.joint_name},
                      {"type", body.type == JointType::kRevolute ? "revolute" : "prismatic"},
                      {"child_link", body.link_name},
                      {"lower", body.limits.lower},
                      {"upper", body.limits.upper},
                      {"velocity", body.limits.velocity},
                      {"effort", body.limits.effort},
                      {"mass_kg", body.mass.mass_kg},
                      {"hull_vertices", hull_vertices(body.shapes)},
                      {"shapes", body.shapes.size()}});
  }
  out["joints"] = joints;
  nlohmann::json links = nlohmann::json::array();
  Eigen::Vector3d position;
  Eigen::Matrix<double, 3, Eigen::Dynamic> jacobian(3, model.dof());
  for (const auto& link : model.links()) {
    link_kinematics(model, e.ws, link, position, jacobian);
    links.push_back({{"name", link.name},
                     {"body", link.body < 0 ? std::string("base") : model.body(link.body).joint_name},
                     {"position", numbers_or_null(position)},
                     {"jacobian", matrix_json(jacobian)}});
  }
  out["links"] = links;
  return out;
}

void print_model_report(std::ostream& out, const RobotModel& model, const Eigen::VectorXd& q,
                        const Eigen::VectorXd& qd, const Eigen::Vector3d& gravity_mps2) {
  const Evaluated e = evaluate(model, q, qd, gravity_mps2);
  out << "model '" << model.name() << "' from " << model.source_file() << "\n";
  out << "  loaded in " << std::fixed << std::setprecision(3) << model.load_time_s() << " s; " << model.links().size()
      << " links merged into " << model.dof() << " moving bodies + base; " << model.locked_joints().size()
      << " movable joints locked\n";
  out << std::setprecision(4) << "  total mass " << model.total_mass_kg() << " kg (base " << model.base_mass().mass_kg
      << " kg, base hull vertices " << hull_vertices(model.base_shapes()) << ")\n";
  out << "  dof " << model.dof() << "\n";
  out << "  " << std::left << std::setw(22) << "joint" << std::right << std::setw(12) << "lower" << std::setw(12)
      << "upper" << std::setw(12) << "velocity" << std::setw(12) << "effort" << std::setw(10) << "mass_kg"
      << std::setw(8) << "shapes" << std::setw(8) << "hull_v" << std::setw(10) << "hull_err" << "\n";
  for (const auto& body : model.bodies()) {
    double hull_error_m = 0.0;
    for (const auto& s : body.shapes) hull_error_m = std::max(hull_error_m, s.hull_error_m);
    out << "  " << std::left << std::setw(22) << body.joint_name << std::right << std::setw(12) << body.limits.lower
        << std::setw(12) << body.limits.upper << std::setw(12) << body.limits.velocity << std::setw(12)
        << body.limits.effort << std::setw(10) << body.mass.mass_kg << std::setw(8) << body.shapes.size()
        << std::setw(8) << hull_vertices(body.shapes) << std::setw(8) << std::setprecision(2) << 1e3 * hull_error_m
        << "mm" << std::setprecision(4) << "\n";
  }
  const Eigen::IOFormat format(6, 0, " ", "\n", "    ", "");
  out << std::setprecision(6) << "  q  = " << q.transpose().format(format) << "\n";
  out << "  qd = " << qd.transpose().format(format) << "\n";
  out << "  M(q) =\n" << e.mass.format(format) << "\n";
  out << "  f(q, qd) =\n" << e.bias.transpose().format(format) << "\n";
  out << "  link origins (world, m):\n";
  Eigen::Vector3d position;
  Eigen::Matrix<double, 3, Eigen::Dynamic> jacobian(3, model.dof());
  for (const auto& link : model.links()) {
    link_kinematics(model, e.ws, link, position, jacobian);
    out << "    " << std::left << std::setw(28) << link.name << std::right << position.transpose().format(format)
        << "\n";
  }
}

}  // namespace safeprio::engine
