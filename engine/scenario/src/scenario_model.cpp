#include "safeprio/engine/scenario/scenario_model.hpp"

#include "safeprio/engine/model/urdf_loader.hpp"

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

ScenarioModel::ScenarioModel(Scenario scenario) : scenario_(std::move(scenario)) {
  robot_ = std::make_shared<RobotModel>(load_scenario_robot(scenario_));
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
  constraints_.emplace(c, names, joint_lower_, joint_upper_, velocity_limits_, torque_limits_, check_point_labels_,
                       obstacle_names);
}

std::string ScenarioModel::link_of(const std::string& frame) const {
  for (const auto& p : scenario_.robot.points)
    if (p.name == frame) return p.link;
  return frame;
}

}  // namespace safeprio::engine
