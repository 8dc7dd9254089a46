// The scenario schema's writer cannot drift from its parser: a scenario that
// uses every key of the schema (schema.hpp) is parsed, written, parsed and
// written again; the two texts must be equal, the written text must contain
// every key the writer is meant to emit, and the scenario test texts must
// themselves use every key of the table (so a key added to the parser without
// the writer fails here).
#include "safeprio/engine/scenario/schema.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>

#include "engine/scenario_support.hpp"

namespace safeprio::engine {
namespace {

// Every key in SI units, every enumerated value of the obstacle and term types.
const std::string kEverySiKey = R"(
name: every_key
robot:
  urdf: ../robots/kuka_lwr4/kuka_lwr4.urdf
  packages: {lwr: ../robots/kuka_lwr4}
  actuated_joints: [joint_1, joint_2, joint_3, joint_4, joint_5, joint_6]
  locked_joints: {joint_7: 0.25}
  inertia: repair
  points:
    - {name: tip, link: link_6, offset: [0, 0, 0.1]}
  world_frame: link_1
  base: {type: fixed, xyz: [0.5, -0.25, 0.125], quaternion_xyzw: [0, 0, 0.6, 0.8]}
initial_state:
  q: [0, 1.5, 0, -1.5, 0, 1.5]
  qd: [0, 0, 0, 0, 0, 0.125]
tasks:
  - name: ee
    type: cartesian_position
    frame: tip
    target: [0.1, -0.6, 0.7]
    kp: 70
    kd: [110, 110, 100]
    lambda: 0.001
    metric: inertia
    pinv_tolerance: 1.0e-8
  - name: posture
    type: posture
    target: [-1.5, 1.5, 0, -1.5, 0, 0]
    kp: 40
    kd: 90
  - name: hand
    type: cartesian_orientation
    frame: tip
    target: [0.1, -0.2, 0.3]
    kp: 30
    kd: 11
  - name: com
    type: center_of_mass
    target: [0, 0.125, 0.5]
    kp: 20
    kd: [9, 9, 8]
priorities:
  rbf_per_task: 4
  width: 1.5
  lower: -10
  upper: 12
obstacles:
  - {name: wall, type: box, center: [0.1, -0.5, 0.7], half_extents: [0.2, 0.005, 0.3], rpy_deg: [0, 0, 30]}
  - {name: ball, type: sphere, center: [0.5, 0.5, 0.5], radius: 0.1}
  - {name: floor, type: plane, normal: [0, 0, 1], offset: -0.01}
constraints:
  aggregation: integral
  sample_stride: 5
  joint_position: {lower: -2.5, upper: [2.5, 2, 2.5, 2, 2.5, 2]}
  joint_velocity: {limits: 1.5}
  torque: {limits: [300, 300, 150, 150, 100, 40]}
  obstacle_distance:
    check_points: [tip, link_4]
    links: [link_6, link_5]
    clearance: 0.02
    link_clearance: {link_6: 0.01}
    self_collision: {clearance: 0.004, exclude: [[link_2, link_4]]}
fitness:
  stride: 20
  terms:
    - {type: tracking, tasks: [ee], norm: l2, stride: 100, weight: 0.5, clip: 4000, scale: 4000}
    - {type: effort, weight: 0.5, clip: 1.0e7, scale: 1.0e7}
episode:
  duration: 2
  dt: 0.002
  divergence_velocity: 50
  stop_at_first_violation: false
optimizer:
  algorithm: cmaes-vanilla
  budget: 123
  exploration: 0.2
  start: [0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3]
  options: {lambda: 8, restart: true, mode: fast}
robustness:
  rollouts: 6
  seed: 9
  fitness: cvar
  level: 0.5
  chunk: 3
  mass: 0.1
  com: 0.005
  damping: [0, 0.25]
  friction: [0.125, 0.5]
  friction_velocity: 0.2
  q0: 0.03125
  target: 0.02
  torque_noise: 0.5
  delay: 0.25
  obstacles: 0.01
repetitions: 3
seed: 42
)";

// The keys of a floating base (a robustness section is refused with one):
// the ground, the feet and the balance constraints.
const std::string kEveryFloatingKey = R"(
name: every_floating_key
robot:
  urdf: ../robots/kuka_lwr4/kuka_lwr4.urdf
  base: {type: floating, xyz: [0.5, -0.25, 0.125], quaternion_xyzw: [0, 0, 0.6, 0.8]}
initial_state: {q: [0, 1.5, 0, -1.5, 0, 1.5, 0]}
tasks:
  - {name: com, type: center_of_mass, target: [0, 0.125, 0.5], kp: 20, kd: 9}
contacts:
  friction: 0.8
  ground_height: -0.125
  feet:
    - {frame: ee, size: [0.2, 0.1, 0.01]}
    - {frame: link_5, size: [0.25, 0.125, 0.02]}
disturbances:
  - {link: link_3, force: [30, -5, 0.5], point: [0, 0.125, 0], start: 0.25, duration: 0.125}
  - {link: link_1, force: [0, 0, -40], start: 0, duration: 2}
constraints:
  balance:
    cop_margin: 0.015
    friction_cone: false
    min_normal_force: 12.5
    com_margin: 0.02
    min_base_height: 0.375
fitness:
  terms: [{type: effort}]
optimizer: {start: [0, 0, 0, 0, 0]}
)";

// The keys in degrees that the SI text cannot hold beside their SI twins.
const std::string kEveryDegreeKey = R"(
robot: {urdf: ../robots/kuka_lwr4/kuka_lwr4.urdf, base: {xyz: [0, 0, 1], rpy_deg: [0, 0, 90]}}
initial_state: {q_deg: [0, 90, 0, -90, 0, 90, 0], qd_deg: [0, 0, 0, 0, 0, 0, 30]}
tasks:
  - {name: posture, type: posture, target_deg: [-90, 90, 0, -90, 0, 0, 0], kp: 40, kd: 90}
  - {name: hand, type: cartesian_position, frame: ee, target: [0.5, 0, 0.7], kp: 70, kd: 110}
  - {name: grip, type: cartesian_orientation, frame: ee, target_deg: [180, 0, 90], kp: 40, kd: 13}
constraints:
  joint_position: {lower_deg: -170, upper_deg: 170}
  joint_velocity: {limits_deg: 100}
fitness:
  terms: [{type: effort}, {type: tracking, task: hand}]
optimizer: {start: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]}
robustness: {rollouts: 4, fitness: quantile, q0_deg: 2}
)";

// Key paths of `node` per schema section ("tasks[]" for list items);
// mappings of user names (packages, options, ...) are not descended into.
void collect(const YAML::Node& node, const std::string& section, std::map<std::string, std::set<std::string>>& out) {
  const auto& sections = schema::sections();
  const bool known = std::any_of(sections.begin(), sections.end(), [&](const auto& s) { return s.path == section; });
  if (!known) return;
  if (node.IsSequence()) {
    for (const auto& item : node) collect(item, section + "[]", out);
    return;
  }
  if (!node.IsMap()) return;
  for (const auto& item : node) {
    const auto key = item.first.as<std::string>();
    out[section].insert(key);
    const std::string child = section.empty() ? key : section + "." + key;
    if (item.second.IsSequence()) {
      for (const auto& element : item.second) collect(element, child + "[]", out);
    } else {
      collect(item.second, child, out);
    }
  }
}

std::map<std::string, std::set<std::string>> keys_in(const std::string& text) {
  std::map<std::string, std::set<std::string>> out;
  collect(YAML::Load(text), "", out);
  return out;
}

TEST(ScenarioSchema, TestTextsUseEveryKeyOfTheSchema) {
  auto used = keys_in(kEverySiKey);
  for (const std::string* text : {&kEveryFloatingKey, &kEveryDegreeKey})
    for (const auto& [section, keys] : keys_in(*text)) used[section].insert(keys.begin(), keys.end());
  for (const auto& section : schema::sections())
    for (const auto& key : section.keys)
      EXPECT_TRUE(used[section.path].count(key)) << "the round-trip texts do not use '" << key << "' of '" << section.path
                                                 << "': add it to this test and to the writer";
}

// The every-key document in two parts: a fixed base with robustness, and a
// floating base with its contacts and balance constraints.
TEST(ScenarioSchema, WriterEmitsEveryKeyAndIsAFixedPointOfTheParser) {
  const Scenario first = testing::parse_text(kEverySiKey);
  const std::string written = to_yaml(first);
  const Scenario second = parse_scenario(written, "written.yaml", "/");
  EXPECT_EQ(to_yaml(second), written);
  const Scenario floating_first = testing::parse_text(kEveryFloatingKey);
  const std::string floating_written = to_yaml(floating_first);
  const Scenario floating = parse_scenario(floating_written, "written.yaml", "/");
  EXPECT_EQ(to_yaml(floating), floating_written);

  auto emitted = keys_in(written);
  for (const auto& [section, keys] : keys_in(floating_written)) emitted[section].insert(keys.begin(), keys.end());
  for (const auto& section : schema::sections()) {
    for (const auto& key : section.keys) {
      const bool input_only =
          std::find(section.input_only.begin(), section.input_only.end(), key) != section.input_only.end();
      const bool present = emitted.count(section.path) && emitted.at(section.path).count(key);
      EXPECT_EQ(present, !input_only) << "'" << section.path << "." << key << "' "
                                      << (input_only ? "is input-only but was written" : "was not written");
    }
  }
  // The values themselves survive (17 significant digits: exact).
  EXPECT_EQ(second.q0, first.q0);
  EXPECT_EQ(second.qd0, first.qd0);
  ASSERT_EQ(second.tasks.size(), 4u);
  EXPECT_EQ(second.tasks[2].type, TaskType::kCartesianOrientation);
  EXPECT_EQ(second.tasks[2].frame, "tip");
  EXPECT_EQ(second.tasks[2].target, first.tasks[2].target);
  EXPECT_EQ(second.tasks[3].type, TaskType::kCenterOfMass);
  EXPECT_EQ(second.tasks[3].kd, first.tasks[3].kd);
  EXPECT_EQ(second.robot.world_frame, "link_1");
  EXPECT_EQ(second.robot.base.xyz_m, first.robot.base.xyz_m);
  EXPECT_EQ(second.robot.base.quaternion_xyzw, first.robot.base.quaternion_xyzw);
  EXPECT_EQ(second.robot.base_type, BaseType::kFixed);
  EXPECT_EQ(floating_first.robot.base_type, BaseType::kFloating);
  EXPECT_EQ(floating.robot.base_type, BaseType::kFloating);
  EXPECT_EQ(floating.robot.base.xyz_m, floating_first.robot.base.xyz_m);
  EXPECT_EQ(floating.robot.base.quaternion_xyzw, floating_first.robot.base.quaternion_xyzw);
  EXPECT_EQ(floating.contacts.friction, 0.8);
  EXPECT_EQ(floating.contacts.ground_height_m, -0.125);
  ASSERT_EQ(floating.contacts.feet.size(), 2u);
  EXPECT_EQ(floating.contacts.feet[1].frame, "link_5");
  EXPECT_EQ(floating.contacts.feet[1].size_m, Eigen::Vector3d(0.25, 0.125, 0.02));
  const BalanceSpec& balance = floating.constraints.balance;
  EXPECT_TRUE(balance.enabled);
  EXPECT_EQ(balance.cop_margin_m, 0.015);
  EXPECT_FALSE(balance.friction_cone);
  EXPECT_EQ(balance.min_normal_force_N, 12.5);
  EXPECT_EQ(balance.com_margin_m, 0.02);
  EXPECT_EQ(balance.min_base_height_m, 0.375);
  EXPECT_FALSE(second.constraints.balance.enabled);
  ASSERT_EQ(floating.disturbances.size(), 2u);
  EXPECT_EQ(floating.disturbances[0].link, "link_3");
  EXPECT_EQ(floating.disturbances[0].force_N, Eigen::Vector3d(30, -5, 0.5));
  EXPECT_EQ(floating.disturbances[0].point_m, Eigen::Vector3d(0, 0.125, 0));
  EXPECT_EQ(floating.disturbances[0].start_s, 0.25);
  EXPECT_EQ(floating.disturbances[0].duration_s, 0.125);
  EXPECT_EQ(floating.disturbances[1].point_m, Eigen::Vector3d::Zero());  // the link's origin
  EXPECT_TRUE(second.disturbances.empty());
  EXPECT_EQ(second.tasks[0].kd, first.tasks[0].kd);
  EXPECT_EQ(second.tasks[0].torque.metric, first.tasks[0].torque.metric);
  EXPECT_EQ(second.tasks[0].torque.lambda, 0.001);
  EXPECT_EQ(second.robot.locked_positions.at("joint_7"), 0.25);
  EXPECT_EQ(second.robot.packages, first.robot.packages);
  EXPECT_EQ(second.robot.inertia, InertiaPolicy::kRepair);
  ASSERT_EQ(second.obstacles.size(), 3u);
  EXPECT_TRUE(second.obstacles[0].pose.rotation.isApprox(first.obstacles[0].pose.rotation, 1e-15));
  EXPECT_EQ(second.obstacles[2].offset_m, -0.01);
  EXPECT_EQ(second.constraints.aggregation, Aggregation::kIntegral);
  EXPECT_EQ(second.constraints.velocity_limits, first.constraints.velocity_limits);
  EXPECT_EQ(second.fitness.terms[0].norm, ErrorNorm::kL2);
  EXPECT_EQ(second.fitness.terms[1].type, FitnessTermType::kEffort);
  EXPECT_EQ(second.fitness.terms[0].tasks, std::vector<std::string>{"ee"});
  EXPECT_EQ(second.fitness.terms[0].stride, 100);
  EXPECT_EQ(second.fitness.terms[1].stride, 20);  // fitness.stride, written out per term
  EXPECT_EQ(second.priorities.width_s, 1.5);
  EXPECT_EQ(second.episode.stop_at_first_violation, false);
  EXPECT_EQ(second.optimizer.options, first.optimizer.options);
  EXPECT_EQ(second.optimizer.start, first.optimizer.start);
  EXPECT_EQ(second.seed, 42u);
  EXPECT_EQ(second.repetitions, 3);
  const RobustnessSpec& b = second.robustness;
  EXPECT_TRUE(b.present);
  EXPECT_EQ(b.rollouts, 6);
  EXPECT_EQ(b.seed, 9u);
  EXPECT_EQ(b.fitness, FitnessAggregation::kCvar);
  EXPECT_EQ(b.level, 0.5);
  EXPECT_EQ(b.chunk, 3);
  EXPECT_EQ(b.mass, 0.1);
  EXPECT_EQ(b.com_m, 0.005);
  EXPECT_EQ(b.damping_Nms, Eigen::Vector2d(0, 0.25));
  EXPECT_EQ(b.friction_Nm, Eigen::Vector2d(0.125, 0.5));
  EXPECT_EQ(b.friction_velocity_radps, 0.2);
  EXPECT_EQ(b.q0_rad, 0.03125);
  EXPECT_EQ(b.target_m, 0.02);
  EXPECT_EQ(b.torque_noise_Nm, 0.5);
  EXPECT_EQ(b.delay, 0.25);
  EXPECT_EQ(b.obstacle_m, 0.01);
}

TEST(ScenarioSchema, DegreeKeysAreWrittenInRadians) {
  const Scenario s = testing::parse_text(kEveryDegreeKey);
  const Scenario back = parse_scenario(to_yaml(s), "written.yaml", "/");
  EXPECT_NEAR(back.q0(1), std::numbers::pi / 2, 1e-15);
  EXPECT_NEAR(back.qd0(6), std::numbers::pi / 6, 1e-15);
  EXPECT_EQ(back.tasks[0].target, s.tasks[0].target);
  EXPECT_EQ(back.tasks[1].target, s.tasks[1].target);
  EXPECT_NEAR(back.tasks[2].target(0), std::numbers::pi, 1e-15);
  // rpy_deg [0, 0, 90] is written as the quaternion of a quarter turn about z.
  EXPECT_LT((back.robot.base.quaternion_xyzw - Eigen::Vector4d(0, 0, std::sqrt(0.5), std::sqrt(0.5))).norm(), 1e-15);
  EXPECT_EQ(back.constraints.joint_lower, s.constraints.joint_lower);
  EXPECT_NEAR(back.constraints.velocity_limits(0), 100.0 * std::numbers::pi / 180.0, 1e-15);
  EXPECT_NEAR(back.robustness.q0_rad, 2.0 * std::numbers::pi / 180.0, 1e-17);
  EXPECT_EQ(back.robustness.fitness, FitnessAggregation::kQuantile);
}

TEST(ScenarioSchema, EverySpellingParsesBackToItsValue) {
  for (const auto& s : schema::kBaseTypes) EXPECT_EQ(schema::parse(schema::kBaseTypes, s.text), s.value);
  EXPECT_EQ(schema::choices(schema::kBaseTypes), "fixed or floating");
  for (const auto& s : schema::kTaskTypes) EXPECT_EQ(schema::parse(schema::kTaskTypes, s.text), s.value);
  for (const auto& s : schema::kObstacleTypes) EXPECT_EQ(schema::parse(schema::kObstacleTypes, s.text), s.value);
  for (const auto& s : schema::kAggregations) EXPECT_EQ(schema::parse(schema::kAggregations, s.text), s.value);
  for (const auto& s : schema::kFitnessTermTypes) EXPECT_EQ(schema::parse(schema::kFitnessTermTypes, s.text), s.value);
  for (const auto& s : schema::kErrorNorms) EXPECT_EQ(schema::parse(schema::kErrorNorms, s.text), s.value);
  for (const auto& s : schema::kFitnessAggregations)
    EXPECT_EQ(schema::parse(schema::kFitnessAggregations, s.text), s.value);
  EXPECT_FALSE(schema::parse(schema::kErrorNorms, "l3").has_value());
  EXPECT_EQ(schema::choices(schema::kObstacleTypes), "box, sphere or plane");
  EXPECT_EQ(schema::choices(schema::kAggregations), "max or integral");
  EXPECT_THROW(schema::keys_of("no.such.section"), std::out_of_range);
}

}  // namespace
}  // namespace safeprio::engine
