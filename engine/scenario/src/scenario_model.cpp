#include "safeprio/engine/scenario/scenario_model.hpp"

#include "safeprio/engine/model/rigid_body_dynamics.hpp"
#include "safeprio/engine/model/urdf_loader.hpp"
#include "safeprio/engine/sim/distance.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include <map>
#include <optional>

namespace safeprio::engine {
namespace {

std::string known_names(const RobotModel& model) {
  std::string names;
  for (const auto& link : model.links()) names += (names.empty() ? "" : ", ") + link.name;
  for (const auto& [name, point] : model.named_points()) names += ", " + name;
  return names;
}

bool is_frame(const RobotModel& robot, const std::string& name) {
  return robot.has_link(name) || robot.named_points().count(name) != 0;
}

}  // namespace

Pose resolve_base(const Scenario& s, const RobotModel& robot) {
  const Pose base = s.robot.base.pose();
  if (s.robot.world_frame.empty()) return base;
  if (!robot.has_link(s.robot.world_frame))
    throw ScenarioError(s.error_prefix("robot.world_frame") + "unknown link '" + s.robot.world_frame + "' of model '" +
                        robot.name() + "'");
  if (s.q0.size() != robot.dof())
    throw ScenarioError(s.error_prefix("initial_state.q") + "expected " + std::to_string(robot.dof()) +
                        " values (the actuated joints of " + robot.name() + "), got " + std::to_string(s.q0.size()));
  // The link's pose at q0 with the root at the origin (the base not yet set).
  const Pose link_in_root = robot.base_pose().inverse() * robot.link_pose(robot.link_index(s.robot.world_frame), s.q0);
  return base * link_in_root.inverse();
}

RobotModel load_scenario_robot(const Scenario& s, const RobotFiles& files) {
  LoadOptions options;
  options.actuated_joints = s.robot.actuated_joints;
  options.locked_positions = s.robot.locked_positions;
  options.packages = s.robot.packages;
  options.inertia = s.robot.inertia;
  options.packages.insert(files.packages.begin(), files.packages.end());  // the scenario's come first
  options.load_collision = files.load_collision;
  std::optional<RobotModel> loaded;
  try {
    loaded.emplace(load_urdf(s.robot.urdf, options));
  } catch (const ModelError& e) {
    const std::string key = e.option().empty() ? "robot" : "robot." + e.option();
    if (e.missing()) throw RobotFilesMissing(s.error_prefix(key) + e.what());
    throw ScenarioError(s.error_prefix(key) + e.what());
  } catch (const std::invalid_argument& e) {
    throw ScenarioError(s.error_prefix("robot") + e.what());
  }
  RobotModel& robot = *loaded;
  for (std::size_t i = 0; i < s.robot.points.size(); ++i) {
    const PointSpec& p = s.robot.points[i];
    const std::string key = "robot.points[" + std::to_string(i) + "]";
    if (!robot.has_link(p.link))
      throw ScenarioError(s.error_prefix(key + ".link") + "unknown link '" + p.link + "' of model '" + robot.name() + "'");
    try {
      robot.add_point(p.name, p.link, p.offset_m);
    } catch (const std::invalid_argument& e) {
      throw ScenarioError(s.error_prefix(key + ".name") + e.what());
    }
  }
  robot.set_base_pose(resolve_base(s, robot));
  return std::move(*loaded);
}

ScenarioModel::ScenarioModel(Scenario scenario, bool with_geometry) : scenario_(std::move(scenario)) {
  RobotFiles files;
  files.load_collision = with_geometry || scenario_.constraints.has_geometry();
  has_geometry_ = files.load_collision;
  robot_ = std::make_shared<RobotModel>(load_scenario_robot(scenario_, files));
  if (!scenario_.robot.world_frame.empty()) {
    // From here on the scenario states the root's pose itself (config.yaml),
    // and the model uses exactly the pose that text parses back to.
    scenario_.robot.base = PoseSpec::from(robot_->base_pose());
    scenario_.robot.world_frame.clear();
    robot_->set_base_pose(scenario_.robot.base.pose());
  }
  const Scenario& s = scenario_;
  RobotModel& robot = *robot_;
  const int dof = robot.dof();
  if (s.q0.size() != dof)
    throw ScenarioError(s.error_prefix("initial_state.q") + "expected " + std::to_string(dof) +
                        " values (the actuated joints of " + robot.name() + "), got " + std::to_string(s.q0.size()));
  for (const auto& task : s.tasks) {
    if (task.frame.empty()) continue;
    if (!is_frame(robot, task.frame))
      throw ScenarioError(s.error_prefix(task.key + ".frame") + "unknown frame '" + task.frame +
                          "' (expected a link or point name: " + known_names(robot) + ")");
  }
  for (std::size_t i = 0; i < s.contacts.feet.size(); ++i) {
    const std::string& frame = s.contacts.feet[i].frame;
    const std::string key = "contacts.feet[" + std::to_string(i) + "].frame";
    if (!robot.has_link(frame))
      throw ScenarioError(s.error_prefix(key) + "unknown link '" + frame + "' (a sole's frame is a link of the model)");
    if (robot.links()[static_cast<std::size_t>(robot.link_index(frame))].body < 0)
      throw ScenarioError(s.error_prefix(key) + "link '" + frame + "' is on the root link, not on a leg");
  }
  for (std::size_t i = 0; i < s.disturbances.size(); ++i) {
    const std::string key = "disturbances[" + std::to_string(i) + "].link";
    const std::string& link = s.disturbances[i].link;
    if (!robot.has_link(link))
      throw ScenarioError(s.error_prefix(key) + "unknown link '" + link + "' (expected a link name: " + known_names(robot) + ")");
    if (s.robot.base_type != BaseType::kFloating && robot.links()[static_cast<std::size_t>(robot.link_index(link))].body < 0)
      throw ScenarioError(s.error_prefix(key) + "link '" + link + "' is on the fixed base: a force on it moves nothing");
  }
  // The reader checks these; a Scenario built in code meets them here.
  if (s.constraints.balance.enabled &&
      (s.robot.base_type != BaseType::kFloating || s.contacts.feet.empty() ||
       s.contacts.feet.size() > static_cast<std::size_t>(kMostFeet)))
    throw ScenarioError(s.error_prefix("constraints.balance") + "balance constraints need a floating base with 1 to " +
                        std::to_string(kMostFeet) + " feet (contacts.feet)");
  for (std::size_t i = 0; i < s.constraints.check_points.size(); ++i) {
    const std::string& name = s.constraints.check_points[i];
    if (!is_frame(robot, name))
      throw ScenarioError(s.error_prefix("constraints.obstacle_distance.check_points[" + std::to_string(i) + "]") +
                          "unknown check point '" + name + "' (expected a link or point name: " + known_names(robot) + ")");
  }

  const ConstraintSpec& c = s.constraints;
  joint_lower_ = c.joint_lower.size() ? c.joint_lower : robot.lower_limits();
  joint_upper_ = c.joint_upper.size() ? c.joint_upper : robot.upper_limits();
  velocity_limits_ = c.velocity_limits.size() ? c.velocity_limits : robot.velocity_limits();
  torque_limits_ = c.torque_limits.size() ? c.torque_limits : robot.effort_limits();
  const auto names = robot.joint_names();
  for (int j = 0; j < dof; ++j) {
    if (c.joint_velocity && !(velocity_limits_(j) > 0))
      throw ScenarioError(s.error_prefix("constraints.joint_velocity.limits") + "the URDF gives no velocity limit for joint '" +
                          names[static_cast<std::size_t>(j)] + "': set limits");
    if (c.torque && !(torque_limits_(j) > 0))
      throw ScenarioError(s.error_prefix("constraints.torque.limits") + "the URDF gives no effort limit for joint '" +
                          names[static_cast<std::size_t>(j)] + "': set limits");
  }
  if (c.joint_position) {
    for (int j = 0; j < dof; ++j) {
      if (!(s.q0(j) >= joint_lower_(j) && s.q0(j) <= joint_upper_(j)))
        throw ScenarioError(s.error_prefix("initial_state.q[" + std::to_string(j) + "]") + "start position of joint '" +
                            names[static_cast<std::size_t>(j)] + "' is outside its limits");
    }
  }

  std::map<std::string, int> seen;
  for (const auto& name : c.check_points) {
    const int count = ++seen[name];
    check_point_labels_.push_back(count == 1 ? name : name + "_" + std::to_string(count));
  }
  std::vector<std::string> obstacle_names;
  for (const auto& obstacle : s.obstacles) obstacle_names.push_back(obstacle.name);
  resolve_geometry();
  std::vector<double> link_clearances;
  for (const auto& label : link_labels_) {
    double clearance = std::isnan(c.link_clearance_all_m) ? c.clearance_m : c.link_clearance_all_m;
    // A per-link clearance names any URDF link merged into the body.
    for (const auto& [link, value] : c.link_clearance_m)
      if (robot.links()[static_cast<std::size_t>(robot.link_index(link))].body ==
          robot.links()[static_cast<std::size_t>(robot.link_index(label))].body)
        clearance = value;
    link_clearances.push_back(clearance);
  }
  constraints_.emplace(c, names, joint_lower_, joint_upper_, velocity_limits_, torque_limits_, check_point_labels_,
                       obstacle_names, link_labels_, link_clearances, self_labels_, c.self_clearance_m,
                       &s.contacts);
}

namespace {

// Whether the moving bodies branch into two or more arms: some body (or the
// base) has at least two child subtrees of two or more moving joints each
// (the iCub's torso carries two arms; a serial arm, or a gripper's single
// finger joints, do not count).
bool branches_into_arms(const RobotModel& robot) {
  const int n = robot.dof();
  std::vector<int> size(static_cast<std::size_t>(n), 1);
  for (int b = n - 1; b >= 0; --b)
    if (robot.body(b).parent >= 0) size[static_cast<std::size_t>(robot.body(b).parent)] += size[static_cast<std::size_t>(b)];
  std::vector<int> arms(static_cast<std::size_t>(n) + 1, 0);  // per parent, index + 1 (0: the base)
  for (int b = 0; b < n; ++b)
    if (size[static_cast<std::size_t>(b)] >= 2 && ++arms[static_cast<std::size_t>(robot.body(b).parent + 1)] >= 2)
      return true;
  return false;
}

}  // namespace

// Which bodies the link constraints and self-collision pairs cover.
void ScenarioModel::resolve_geometry() {
  // An unset self_collision: on for link constraints on a multi-arm robot.
  if (!scenario_.constraints.self_collision)
    scenario_.constraints.self_collision = scenario_.constraints.has_links() && branches_into_arms(*robot_);
  const Scenario& s = scenario_;
  const ConstraintSpec& c = s.constraints;
  const RobotModel& robot = *robot_;
  const std::string d = "constraints.obstacle_distance";
  auto body_of_link = [&](const std::string& link, const std::string& key) {
    if (!robot.has_link(link))
      throw ScenarioError(s.error_prefix(key) + "unknown link '" + link + "' (expected a link name: " +
                          known_names(robot) + ")");
    const int body = robot.links()[static_cast<std::size_t>(robot.link_index(link))].body;
    return body;
  };
  if (has_geometry_)
    for (int b = 0; b < robot.dof(); ++b)
      if (robot.body(b).shapes.empty()) unchecked_links_.push_back(robot.body(b).link_name);
  std::vector<int> bodies;
  if (c.all_links) {
    for (int b = 0; b < robot.dof(); ++b)
      if (!robot.body(b).shapes.empty()) bodies.push_back(b);
  } else {
    for (std::size_t i = 0; i < c.links.size(); ++i) {
      const std::string key = d + ".links[" + std::to_string(i) + "]";
      const int body = body_of_link(c.links[i], key);
      if (body < 0)
        throw ScenarioError(s.error_prefix(key) + "link '" + c.links[i] + "' is on the fixed base: it cannot move");
      if (robot.body(body).shapes.empty())
        throw ScenarioError(s.error_prefix(key) + "link '" + c.links[i] + "' (body of joint '" +
                            robot.body(body).joint_name + "') has no collision geometry: it cannot be checked");
      if (std::find(bodies.begin(), bodies.end(), body) == bodies.end()) bodies.push_back(body);
    }
  }
  for (const auto& entry : c.link_clearance_m) {
    const std::string& link = entry.first;
    const int body = body_of_link(link, d + ".link_clearance." + link);
    if (std::find(bodies.begin(), bodies.end(), body) == bodies.end())
      throw ScenarioError(s.error_prefix(d + ".link_clearance." + link) + "link '" + link +
                          "' is not among the constrained links");
  }
  link_bodies_ = bodies;
  for (const int b : bodies) link_labels_.push_back(robot.body(b).link_name);
  if (!*c.self_collision) return;

  // Self-collision: every pair of moving bodies with shapes except parent
  // and child (they share a joint), pairs closer than the clearance at q0
  // (in contact by construction) and the listed exclusions.
  std::set<std::pair<int, int>> excluded;
  for (std::size_t i = 0; i < c.self_exclude.size(); ++i) {
    const std::string key = d + ".self_collision.exclude[" + std::to_string(i) + "]";
    const int a = body_of_link(c.self_exclude[i].first, key);
    const int b = body_of_link(c.self_exclude[i].second, key);
    excluded.insert({std::min(a, b), std::max(a, b)});
  }
  DynamicsWorkspace ws(robot);
  forward_kinematics(robot, ws, s.q0, Eigen::VectorXd::Zero(robot.dof()));
  // Body −1 is the fixed base (its shapes: the root link and what is merged into it).
  auto pose = [&](int b) {
    if (b < 0) return robot.base_pose();
    const BodyState& state = ws.bodies[static_cast<std::size_t>(b)];
    return Pose{state.rotation, state.origin_m};
  };
  auto shapes = [&](int b) -> const std::vector<CollisionShape>& {
    return b < 0 ? robot.base_shapes() : robot.body(b).shapes;
  };
  std::string base_label = "base";  // the root link: the base's link at the base frame
  for (const auto& link : robot.links())
    if (link.body < 0 && link.in_body.translation_m.isZero(0.0) && link.in_body.rotation.isIdentity(0.0)) {
      base_label = link.name;
      break;
    }
  auto label = [&](int b) { return b < 0 ? base_label : robot.body(b).link_name; };
  for (int a = -1; a < robot.dof(); ++a) {
    if (shapes(a).empty()) continue;
    for (int b = a + 1; b < robot.dof(); ++b) {
      if (shapes(b).empty() || robot.body(b).parent == a || (a >= 0 && robot.body(a).parent == b)) continue;
      if (excluded.count({a, b})) continue;
      const double at_q0 = shapes_distance(shapes(a), pose(a), shapes(b), pose(b)).distance_m;
      if (at_q0 <= c.self_clearance_m) continue;
      self_pairs_.emplace_back(a, b);
      self_labels_.push_back(label(a) + "__" + label(b));
    }
  }
}

std::string ScenarioModel::link_of(const std::string& frame) const {
  for (const auto& p : scenario_.robot.points)
    if (p.name == frame) return p.link;
  return frame;
}

}  // namespace safeprio::engine
