#include "safeprio/engine/rollout/geometry_audit.hpp"

#include "safeprio/engine/rollout/rollout.hpp"

#include <cmath>
#include <functional>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace safeprio::engine {
namespace {

nlohmann::json approach_json(const ClosestApproach& a, const char* other_key) {
  nlohmann::json j = {{"link", a.link}, {"joint", a.joint}, {other_key, a.other}};
  j["distance_m"] = std::isfinite(a.distance_m) ? nlohmann::json(a.distance_m) : nlohmann::json(nullptr);
  j["time_s"] = a.time_s;
  j["touches"] = a.distance_m <= 0.0;
  j["point_m"] = {a.on_robot_m.x(), a.on_robot_m.y(), a.on_robot_m.z()};
  return j;
}

void keep_closest(ClosestApproach& a, const DistanceResult& d, double time_s) {
  if (d.distance_m < a.distance_m) {
    a.distance_m = d.distance_m;
    a.time_s = time_s;
    a.on_robot_m = d.on_robot_m;
  }
}

std::string mm(double m) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(1) << m * 1000.0 << " mm";
  return out.str();
}

}  // namespace

bool GeometryAudit::touches() const {
  for (const auto* list : {&obstacles, &self})
    for (const auto& a : *list)
      if (a.distance_m <= 0.0) return true;
  return false;
}

const ClosestApproach* GeometryAudit::closest() const {
  const ClosestApproach* best = nullptr;
  for (const auto& a : obstacles)
    if (!best || a.distance_m < best->distance_m) best = &a;
  return best;
}

nlohmann::json GeometryAudit::json() const {
  nlohmann::json j;
  j["touches"] = touches();
  j["summary"] = summary();
  nlohmann::json list = nlohmann::json::array();
  for (const auto& a : obstacles) list.push_back(approach_json(a, "obstacle"));
  j["obstacles"] = list;
  list = nlohmann::json::array();
  for (const auto& a : self) list.push_back(approach_json(a, "other_link"));
  j["self"] = list;
  j["not_checked"] = not_checked;
  j["fitness"] = std::isfinite(fitness) ? nlohmann::json(fitness) : nlohmann::json(nullptr);
  j["violated_constraints"] = violated;
  j["constraints"] = constraints;
  j["status"] = status;
  j["states_measured"] = states;
  return j;
}

std::string GeometryAudit::summary() const {
  std::ostringstream out;
  const ClosestApproach* c = closest();
  const ClosestApproach* worst_self = nullptr;
  for (const auto& a : self)
    if (!worst_self || a.distance_m < worst_self->distance_m) worst_self = &a;
  out << (touches() ? "GEOMETRY TOUCHES" : "geometry clear");
  if (c) {
    out << ": closest " << c->link << " to " << c->other << " " << mm(c->distance_m) << " at t = " << std::fixed
        << std::setprecision(2) << c->time_s << " s";
  } else {
    out << ": no obstacle or no collision shapes to measure";
  }
  if (worst_self)
    out << "; self " << worst_self->link << " to " << worst_self->other << " " << mm(worst_self->distance_m);
  if (!not_checked.empty()) out << "; " << not_checked.size() << " links without geometry not checked";
  return out.str();
}

GeometryAudit audit_geometry(const ScenarioModel& model, const Eigen::VectorXd& params) {
  if (!model.has_geometry())
    throw std::invalid_argument("audit_geometry: the scenario model was loaded without collision geometry");
  const RobotModel& robot = model.robot();
  const Scenario& s = model.scenario();
  GeometryAudit audit;
  audit.not_checked = model.unchecked_links();
  Rollout rollout(model);
  std::vector<int> bodies;
  if (!robot.base_shapes().empty()) bodies.push_back(-1);
  for (int b = 0; b < robot.dof(); ++b)
    if (!robot.body(b).shapes.empty()) bodies.push_back(b);
  std::string base_label = "base";
  for (const auto& link : robot.links())
    if (link.body < 0 && link.in_body.translation_m.isZero(0.0) && link.in_body.rotation.isIdentity(0.0)) {
      base_label = link.name;
      break;
    }
  auto label = [&](int b) { return b < 0 ? base_label : robot.body(b).link_name; };
  for (const int b : bodies)
    for (const auto& o : s.obstacles)
      audit.obstacles.push_back(ClosestApproach{label(b), b < 0 ? "" : robot.body(b).joint_name, o.name});
  for (const auto& [a, b] : model.self_pairs())
    audit.self.push_back(ClosestApproach{label(a), a < 0 ? "" : robot.body(a).joint_name, label(b)});

  std::function<void(SimWorld&)> measure = [&](SimWorld& w) {
    const double t = w.time_s();
    std::size_t k = 0;
    for (const int b : bodies)
      for (std::size_t o = 0; o < s.obstacles.size(); ++o) keep_closest(audit.obstacles[k++], w.body_distance(b, static_cast<int>(o)), t);
    for (std::size_t p = 0; p < model.self_pairs().size(); ++p) {
      const auto [a, b] = model.self_pairs()[p];
      keep_closest(audit.self[p], w.body_pair_distance(a, b), t);
    }
    ++audit.states;
  };
  RolloutOptions options;
  options.on_state = &measure;
  const RolloutResult r = rollout.run(params, options);
  audit.fitness = r.fitness;
  audit.violated = r.violated_count();
  audit.constraints = static_cast<int>(r.constraints.size());
  audit.status = r.status;
  return audit;
}

}  // namespace safeprio::engine
