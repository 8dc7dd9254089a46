#include "safeprio/engine/model/model_report.hpp"

#include "safeprio/engine/model/rigid_body_dynamics.hpp"
#include "safeprio/optimize/json_number.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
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
  out["load_report"] = load_report_json(model);
  return out;
}

nlohmann::json load_report_json(const RobotModel& model) {
  const LoadReport& r = model.load_report();
  nlohmann::json clearances = nlohmann::json::array();
  for (const auto& c : r.clearances) {
    auto finite_or_null = [](double d) { return std::isfinite(d) ? nlohmann::json(d) : nlohmann::json(); };
    clearances.push_back({{"joint", c.joint},
                          {"parent_link", c.parent_link},
                          {"child_link", c.child_link},
                          {"parent_distance_m", finite_or_null(c.parent_distance_m)},
                          {"child_distance_m", finite_or_null(c.child_distance_m)}});
  }
  return {{"merged", r.merged}, {"repaired", r.repaired}, {"ignored", r.ignored}, {"clearances", clearances}};
}

int print_load_check(std::ostream& out, const RobotModel& model) {
  const LoadReport& r = model.load_report();
  auto section = [&out](const char* title, const std::vector<std::string>& items) {
    out << "  " << title << " (" << items.size() << "):\n";
    for (const auto& item : items) out << "    " << item << "\n";
  };
  section("merged", r.merged);
  section("repaired", r.repaired);
  section("ignored", r.ignored);
  int far = 0;
  int checked = 0;
  double worst = 0.0;
  for (const auto& c : r.clearances) {
    if (!std::isfinite(c.distance_m())) continue;  // neither link has shapes
    ++checked;
    worst = std::max(worst, c.distance_m());
    if (c.distance_m() > kJointClearanceWarning_m) ++far;
  }
  out << std::fixed << std::setprecision(1) << "  joint origins vs the collision shapes of the links they join: "
      << checked << " joints checked, largest gap " << 1e3 * worst << " mm, " << far << " beyond "
      << 1e3 * kJointClearanceWarning_m << " mm\n";
  for (const auto& c : r.clearances) {
    if (!std::isfinite(c.distance_m()) || c.distance_m() <= kJointClearanceWarning_m) continue;
    auto gap = [](double d, const std::string& link) {
      std::ostringstream text;
      text << std::fixed << std::setprecision(1);
      if (std::isfinite(d)) {
        text << 1e3 * d << " mm from link '" << link << "'";
      } else {
        text << "link '" << link << "' has no shapes";
      }
      return text.str();
    };
    out << "    FAR joint '" << c.joint << "': " << gap(c.parent_distance_m, c.parent_link) << ", "
        << gap(c.child_distance_m, c.child_link) << " (a mesh in the wrong frame, unit or scale?)\n";
  }
  // A link mesh turned about its own origin keeps the joint on the child's
  // shapes, so also list the largest gaps on the parent side: on a sound
  // robot they are link frames placed at the far joint (DH-style), with a
  // mesh in the wrong frame they are most of the joints.
  std::vector<const JointClearance*> by_parent;
  for (const auto& c : r.clearances) {
    if (std::isfinite(c.parent_distance_m)) by_parent.push_back(&c);
  }
  std::sort(by_parent.begin(), by_parent.end(),
            [](const JointClearance* a, const JointClearance* b) { return a->parent_distance_m > b->parent_distance_m; });
  int beyond = 0;
  for (const auto* c : by_parent) beyond += c->parent_distance_m > kJointClearanceWarning_m ? 1 : 0;
  out << "  parent side alone: " << beyond << " of " << by_parent.size() << " joints beyond "
      << 1e3 * kJointClearanceWarning_m << " mm from their parent link's shapes";
  for (std::size_t i = 0; i < std::min<std::size_t>(by_parent.size(), 3); ++i) {
    out << (i == 0 ? "; largest: '" : ", '") << by_parent[i]->joint << "' " << 1e3 * by_parent[i]->parent_distance_m
        << " mm";
  }
  out << "\n";
  // A moving body without shapes is invisible to link-geometry constraints
  // and to the audit (docs/GEOMETRY.md): say which.
  std::vector<std::string> shapeless;
  for (int b = 0; b < model.dof(); ++b)
    if (model.body(b).shapes.empty())
      shapeless.push_back(model.body(b).link_name + " (joint " + model.body(b).joint_name + ")");
  section("moving links without collision shapes, not checked by link constraints or the audit", shapeless);
  return far;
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
  for (const auto& note : model.load_report().repaired) out << "  repaired: " << note << "\n";
  for (const auto& note : model.load_report().ignored) out << "  ignored: " << note << "\n";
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
