// Resolving a scenario against its robot: errors keep FILE:LINE: KEY, points
// may share their own link's name, robot.base and robot.world_frame place the
// robot once, and the resolved scenario is a fixed point of to_yaml.
#include "safeprio/engine/scenario/scenario_model.hpp"

#include "safeprio/engine/rollout/rollout.hpp"

#include "engine/scenario_support.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <numbers>

namespace safeprio::engine {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;
using testing::edited;
using testing::parse_text;

using testing::error_of;

// 1-based line of the first occurrence of `needle` in `text` (the reference
// the messages are checked against, counted here independently).
int line_of(const std::string& text, const std::string& needle) {
  const auto at = text.find(needle);
  if (at == std::string::npos) throw std::logic_error("test fixture: '" + needle + "' not in the text");
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
}

std::string resolve_error(const std::string& text) {
  return error_of([&] { ScenarioModel(parse_text(text, "bad.yaml")); });
}

std::string where(const std::string& text, const std::string& needle, const std::string& key) {
  return "bad.yaml:" + std::to_string(line_of(text, needle)) + ": " + key + ": ";
}

TEST(ScenarioModelErrors, LockedJointThatIsNotMovableNamesFileLineAndKey) {
  const std::string text = edited("rb1", "robot:\n", "robot:\n  locked_joints: {joint_8: 0.1}\n");
  EXPECT_THAT(resolve_error(text), AllOf(StartsWith(where(text, "joint_8", "robot.locked_joints.joint_8")),
                                        HasSubstr("locked joint 'joint_8' is not a movable joint")));
}

TEST(ScenarioModelErrors, ActuatedJointNotInTheFileNamesTheListItem) {
  const std::string text = edited("rb1", "robot:\n", "robot:\n  actuated_joints: [joint_1,\n    joint_9]\n");
  EXPECT_THAT(resolve_error(text),
              AllOf(StartsWith(where(text, "joint_9", "robot.actuated_joints[1]")), HasSubstr("joint 'joint_9'")));
}

TEST(ScenarioModelErrors, StartOutsideTheLimitsNamesTheJointsLine) {
  // q_deg given on its own line: the element's line is that line.
  const std::string text = edited("rb1", "q_deg: [0, 90, 0, -90, 0, 90, 0]", "q_deg: [0, 90, 0, -90, 0, 90,\n    175]");
  EXPECT_THAT(resolve_error(text), AllOf(StartsWith(where(text, "175]", "initial_state.q[6]")),
                                        HasSubstr("start position of joint 'joint_7' is outside its limits")));
  const std::string six = edited("rb1", "robot:\n",
                                 "robot:\n  actuated_joints: [joint_1, joint_2, joint_3, joint_4, joint_5, joint_6]\n");
  EXPECT_THAT(resolve_error(six),
              AllOf(StartsWith(where(six, "q_deg", "initial_state.q")), HasSubstr("expected 6 values")));
}

TEST(ScenarioModelErrors, UnknownFramesNameFileLineAndKey) {
  const std::string task = edited("rb1", "frame: dh_frame_4", "frame: elbow_link");
  EXPECT_THAT(resolve_error(task), AllOf(StartsWith(where(task, "frame: elbow_link", "tasks[1].frame")),
                                        HasSubstr("unknown frame 'elbow_link'"), HasSubstr("dh_frame_4")));
  const std::string check = edited("rb1", "check_points: [ee,", "check_points: [tool,");
  EXPECT_THAT(resolve_error(check),
              AllOf(StartsWith(where(check, "check_points: [tool", "constraints.obstacle_distance.check_points[0]")),
                    HasSubstr("unknown check point 'tool'")));
  const std::string world = edited("rb1", "robot:\n", "robot:\n  world_frame: floor_link\n");
  EXPECT_THAT(resolve_error(world), AllOf(StartsWith(where(world, "world_frame", "robot.world_frame")),
                                         HasSubstr("unknown link 'floor_link'")));
  const std::string point = edited("rb1", "robot:\n", "robot:\n  points:\n    - {name: tip, link: link_9}\n");
  EXPECT_THAT(resolve_error(point), AllOf(StartsWith(where(point, "link: link_9", "robot.points[0].link")),
                                         HasSubstr("unknown link 'link_9'")));
}

TEST(ScenarioModelPoints, APointMayShareItsOwnLinksNameButNoOtherLinks) {
  const std::string own =
      edited("rb1", "robot:\n", "robot:\n  points:\n    - {name: link_7, link: link_7, offset: [0, 0, 0.1]}\n");
  const ScenarioModel model(parse_text(own));
  const BodyPoint p = model.robot().point("link_7");
  const LinkFrame& link = model.robot().links()[static_cast<std::size_t>(model.robot().link_index("link_7"))];
  EXPECT_EQ(p.body, link.body);
  EXPECT_LT((p.offset_m - link.in_body.apply(Eigen::Vector3d(0, 0, 0.1))).norm(), 1e-15);
  EXPECT_EQ(model.link_of("link_7"), "link_7");

  const std::string other =
      edited("rb1", "robot:\n", "robot:\n  points:\n    - {name: link_6, link: link_7, offset: [0, 0, 0.1]}\n");
  EXPECT_THAT(resolve_error(other),
              AllOf(StartsWith(where(other, "name: link_6", "robot.points[0].name")),
                    HasSubstr("'link_6' is the name of another link"), HasSubstr("than the one it is fixed on ('link_7')")));
  const std::string twice = edited("rb1", "robot:\n",
                                   "robot:\n  points:\n    - {name: tip, link: link_7}\n    - {name: tip, link: link_6}\n");
  EXPECT_THAT(resolve_error(twice), AllOf(StartsWith(where(twice, "name: tip, link: link_6", "robot.points[1].name")),
                                         HasSubstr("already a point")));
}

// RB1 with the whole world moved by T (a turn about the vertical and a
// shift, so gravity keeps its direction): stating the base pose and giving the
// targets and the wall in the moved world must give the same rollout.
TEST(ScenarioModelBase, BasePoseWithWorldCoordinatesGivesTheSameRolloutAsTheOriginal) {
  Scenario original = parse_text(testing::short_rb("rb1", "2"));
  // RB1's l1 tracking norm depends on the world's axes; the Euclidean one does not.
  original.fitness.terms[0].norm = ErrorNorm::kL2;
  Scenario moved = original;
  const Pose t{Eigen::AngleAxisd(2.2, Eigen::Vector3d::UnitZ()).toRotationMatrix(), Eigen::Vector3d(1.0, -2.0, 0.5)};
  moved.robot.base = PoseSpec::from(t);
  for (auto& task : moved.tasks)
    if (task.type == TaskType::kCartesianPosition) task.target = t.apply(task.target.head<3>());
  for (auto& o : moved.obstacles) o.pose = t * o.pose;
  const ScenarioModel a(original), b(moved);
  Rollout ra(a), rb(b);
  RolloutOptions options;
  options.record_stride = 10;
  const Eigen::VectorXd alpha = Eigen::Vector3d(0.8, 0.6, 0.3);
  const RolloutResult x = ra.run_fixed_alpha(alpha, options), y = rb.run_fixed_alpha(alpha, options);
  ASSERT_EQ(x.steps, y.steps);
  ASSERT_EQ(x.series.values.size(), y.series.values.size());
  const std::size_t q0 = x.series.column("q_joint_1");
  for (std::size_t r = 0; r < x.series.rows(); ++r)
    for (std::size_t j = 0; j < 7; ++j) ASSERT_NEAR(x.series.at(r, q0 + j), y.series.at(r, q0 + j), 1e-9) << r;
  EXPECT_NEAR(x.fitness, y.fitness, 1e-9);
  for (std::size_t i = 0; i < x.constraints.size(); ++i) EXPECT_NEAR(x.constraints[i], y.constraints[i], 1e-9) << i;
  // The recorded positions are world positions: the moved ones are T of the original ones.
  const std::size_t px = x.series.column("pos_ee_x");
  const std::size_t last = x.series.rows() - 1;
  const Eigen::Vector3d p(x.series.at(last, px), x.series.at(last, px + 1), x.series.at(last, px + 2));
  const Eigen::Vector3d pm(y.series.at(last, px), y.series.at(last, px + 1), y.series.at(last, px + 2));
  EXPECT_LT((pm - t.apply(p)).norm(), 1e-9);
}

TEST(ScenarioModelBase, WorldFrameIsResolvedOnceAndConfigYamlIsAFixedPoint) {
  // The world is link_1's frame at q0: the root then sits below the world's origin.
  const std::string text = edited("rb1", "robot:\n", "robot:\n  world_frame: link_1\n  base: {xyz: [0, 0, 0.2]}\n");
  const ScenarioModel model(parse_text(text));
  EXPECT_TRUE(model.scenario().robot.world_frame.empty());
  const RobotModel& robot = model.robot();
  const Pose link_1 = robot.link_pose(robot.link_index("link_1"), model.scenario().q0);
  EXPECT_LT((link_1.translation_m - Eigen::Vector3d(0, 0, 0.2)).norm(), 1e-12);
  EXPECT_LT((link_1.rotation - Eigen::Matrix3d::Identity()).norm(), 1e-12);

  const std::string config = to_yaml(model.scenario());
  EXPECT_THAT(config, HasSubstr("quaternion_xyzw"));
  EXPECT_THAT(config, ::testing::Not(HasSubstr("world_frame")));
  const ScenarioModel again(parse_scenario(config, "config.yaml", "/"));
  EXPECT_EQ(to_yaml(again.scenario()), config);
  EXPECT_EQ(again.robot().base_pose().rotation, robot.base_pose().rotation);
  EXPECT_EQ(again.robot().base_pose().translation_m, robot.base_pose().translation_m);
}

TEST(ScenarioModelBase, BaseKeysAreValidated) {
  const std::string both =
      edited("rb1", "robot:\n", "robot:\n  base: {rpy_deg: [0, 0, 90], quaternion_xyzw: [0, 0, 0, 1]}\n");
  EXPECT_THAT(error_of([&] { parse_text(both, "bad.yaml"); }),
              AllOf(HasSubstr("robot.base.quaternion_xyzw"), HasSubstr("not both")));
  const std::string unnormed = edited("rb1", "robot:\n", "robot:\n  base: {quaternion_xyzw: [0, 0, 1, 1]}\n");
  EXPECT_THAT(error_of([&] { parse_text(unnormed, "bad.yaml"); }), HasSubstr("expected a unit quaternion"));
  const Scenario turned = parse_text(edited("rb1", "robot:\n", "robot:\n  base: {xyz: [1, 2, 3], rpy_deg: [0, 0, 90]}\n"));
  const Pose pose = turned.robot.base.pose();
  EXPECT_LT((pose.apply(Eigen::Vector3d(1, 0, 0)) - Eigen::Vector3d(1, 3, 3)).norm(), 1e-15);
}

// The bundled example: its orientation target is the tool's start rotation
// turned a quarter turn about the vertical, so the error starts at π/2, and
// with the orientation task off its start is RB1's start rollout.
TEST(ScenarioModelExample, Rb1OrientationStartsAQuarterTurnAwayAndItsStartIsRb1s) {
  const ScenarioModel example(parse_text(testing::short_rb("rb1_orientation", "2")));
  ASSERT_EQ(example.scenario().tasks[1].type, TaskType::kCartesianOrientation);
  Rollout rollout(example);
  RolloutOptions options;
  options.record_stride = 1000;
  const RolloutResult r = rollout.run(example.scenario().optimizer.start, options);
  EXPECT_NEAR(r.series.at(0, r.series.column("err_tool_orientation")), std::numbers::pi / 2, 1e-12);
  const ScenarioModel rb1(parse_text(testing::short_rb("rb1", "2")));
  Rollout base(rb1);
  const RolloutResult b = base.run(rb1.scenario().optimizer.start, options);
  EXPECT_EQ(r.fitness, b.fitness);
  EXPECT_EQ(r.constraints, b.constraints);
}

}  // namespace
}  // namespace safeprio::engine
