#include "safeprio/engine/scenario/scenario.hpp"
#include "safeprio/engine/scenario/scenario_model.hpp"
#include "safeprio/engine/rollout/rollout.hpp"

#include "engine/scenario_support.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>

#include <numbers>

namespace safeprio::engine {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using testing::edited;
using testing::parse_text;

using testing::error_of;

TEST(Scenario, Rb1ParsesToThePapersSetting) {
  const Scenario s = load_scenario(testing::scenario_path("rb1"));
  EXPECT_EQ(s.name, "rb1");
  ASSERT_EQ(s.tasks.size(), 3u);
  EXPECT_EQ(s.parameter_count(), 15);
  EXPECT_DOUBLE_EQ(s.q0(1), std::numbers::pi / 2);
  EXPECT_DOUBLE_EQ(s.q0(3), -std::numbers::pi / 2);
  EXPECT_EQ(s.tasks[0].kp, Eigen::Vector3d::Constant(70));
  EXPECT_EQ(s.tasks[2].kd, Eigen::VectorXd::Constant(7, 90));
  EXPECT_EQ(s.constraints.aggregation, Aggregation::kIntegral);
  EXPECT_EQ(s.constraints.check_points.size(), 4u);
  EXPECT_EQ(s.episode.steps(), 20000);
  EXPECT_EQ(s.optimizer.start.segment(5, 5), Eigen::VectorXd::Constant(5, 14));
  EXPECT_EQ(s.bounds().lower, Eigen::VectorXd::Constant(15, -14));
}

TEST(Scenario, Rb2HasItsOwnElbowGainsSecondWallAndVelocityLimits) {
  const Scenario s = load_scenario(testing::scenario_path("rb2"));
  EXPECT_EQ(s.tasks[0].kp, Eigen::Vector3d::Constant(70));  // K_p = [70, 20, 40], K_d = [110, 60, 90]
  EXPECT_EQ(s.tasks[1].kp, Eigen::Vector3d::Constant(20));
  EXPECT_EQ(s.tasks[1].kd, Eigen::Vector3d::Constant(60));
  EXPECT_EQ(s.tasks[2].kp, Eigen::VectorXd::Constant(7, 40));
  EXPECT_EQ(s.obstacles.size(), 2u);
  EXPECT_TRUE(s.constraints.joint_velocity);
  EXPECT_DOUBLE_EQ(s.constraints.velocity_limits(3), 2.26);
}

TEST(Scenario, BaseTypeIsFixedByDefaultFloatingOnRequestAndNothingElse) {
  EXPECT_EQ(load_scenario(testing::scenario_path("rb1")).robot.base_type, BaseType::kFixed);
  const std::string robot = "  urdf: ../robots/kuka_lwr4/kuka_lwr4.urdf\n";
  const std::string feet = "contacts: {friction: 0.7, ground_height: 0.25, feet: [{frame: link_7, size: [0.2, 0.1, 0.01]}]}\n";
  const Scenario mapped = parse_text(
      edited("rb1", robot, robot + "  base: {type: floating, xyz: [0, 0, 0.5], rpy_deg: [0, 0, 90]}\n") + feet);
  EXPECT_EQ(mapped.robot.base_type, BaseType::kFloating);
  EXPECT_EQ(mapped.robot.base.xyz_m, Eigen::Vector3d(0, 0, 0.5));
  ASSERT_EQ(mapped.contacts.feet.size(), 1u);
  EXPECT_EQ(mapped.contacts.feet[0].frame, "link_7");
  EXPECT_EQ(mapped.contacts.feet[0].size_m, Eigen::Vector3d(0.2, 0.1, 0.01));
  EXPECT_EQ(mapped.contacts.friction, 0.7);
  EXPECT_EQ(mapped.contacts.ground_height_m, 0.25);
  const Scenario short_form = parse_text(edited("rb1", robot, robot + "  base: floating\n") + feet);
  EXPECT_EQ(short_form.robot.base_type, BaseType::kFloating);
  EXPECT_TRUE(short_form.robot.base.is_identity());
  EXPECT_EQ(parse_text(edited("rb1", robot, robot + "  base: {type: fixed}\n")).robot.base_type, BaseType::kFixed);
  EXPECT_THAT(error_of([&] { parse_text(edited("rb1", robot, robot + "  base: {type: free}\n"), "bad.yaml"); }),
              AllOf(HasSubstr("bad.yaml"), HasSubstr("robot.base.type"), HasSubstr("expected fixed or floating"),
                    HasSubstr("'free'")));
  EXPECT_THAT(error_of([&] { parse_text(edited("rb1", robot, robot + "  base: loose\n"), "bad.yaml"); }),
              AllOf(HasSubstr("robot.base"), HasSubstr("expected fixed or floating"), HasSubstr("'loose'")));
  // A floating base needs its feet; feet need a floating base; a sole has a size.
  EXPECT_THAT(error_of([&] { parse_text(edited("rb1", robot, robot + "  base: floating\n"), "bad.yaml"); }),
              AllOf(HasSubstr("bad.yaml"), HasSubstr("robot.base.type"), HasSubstr("contacts")));
  EXPECT_THAT(error_of([&] { parse_text(testing::read_text(testing::scenario_path("rb1")) + feet, "bad.yaml"); }),
              AllOf(HasSubstr("contacts"), HasSubstr("floating base")));
  EXPECT_THAT(error_of([&] {
                parse_text(edited("rb1", robot, robot + "  base: floating\n") +
                               "contacts: {feet: [{frame: link_7, size: [0.2, 0, 0.01]}]}\n",
                           "bad.yaml");
              }),
              AllOf(HasSubstr("contacts.feet[0].size"), HasSubstr("positive")));
  // The writer keeps the type and the contacts.
  const Scenario back = parse_scenario(to_yaml(short_form), "config.yaml", "/");
  EXPECT_EQ(back.robot.base_type, BaseType::kFloating);
  EXPECT_EQ(back.contacts.feet[0].size_m, short_form.contacts.feet[0].size_m);
  EXPECT_EQ(back.contacts.ground_height_m, 0.25);
}

// constraints.balance: a floating base only, margins and forces >= 0, a CoP
// margin inside the soles; and robustness needs a fixed base (for now).
TEST(Scenario, BalanceNeedsAFloatingBaseAndRobustnessAFixedOne) {
  const std::string robot = "  urdf: ../robots/kuka_lwr4/kuka_lwr4.urdf\n";
  const std::string feet = "contacts: {friction: 0.7, feet: [{frame: link_7, size: [0.2, 0.1, 0.01]}]}\n";
  const std::string floating = edited("rb1", robot, robot + "  base: floating\n") + feet;
  auto with_balance = [](const std::string& text, const std::string& balance) {
    const auto at = text.find("constraints:\n");
    return std::string(text).insert(at + 13, "  balance: " + balance + "\n");
  };
  const Scenario all = parse_text(with_balance(floating, "true"));
  EXPECT_TRUE(all.constraints.balance.enabled);
  EXPECT_EQ(all.constraints.balance.cop_margin_m, 0.01);  // the defaults
  EXPECT_TRUE(all.constraints.balance.friction_cone);
  EXPECT_EQ(all.constraints.balance.min_normal_force_N, 10.0);
  EXPECT_EQ(all.constraints.balance.com_margin_m, 0.01);
  EXPECT_FALSE(all.constraints.balance.min_base_height_m.has_value());
  EXPECT_FALSE(parse_text(with_balance(floating, "false")).constraints.balance.enabled);
  EXPECT_FALSE(parse_text(floating).constraints.balance.enabled);
  const Scenario some = parse_text(with_balance(floating, "{friction_cone: false, min_base_height: 0.4}"));
  EXPECT_FALSE(some.constraints.balance.friction_cone);
  EXPECT_EQ(some.constraints.balance.min_base_height_m, 0.4);
  // The balance line: the line after "constraints:".
  const std::string fixed_text = with_balance(testing::read_text(testing::scenario_path("rb1")), "true");
  const int line = 2 + static_cast<int>(std::count(fixed_text.begin(), fixed_text.begin() + fixed_text.find("constraints:\n"), '\n'));
  EXPECT_THAT(error_of([&] { parse_text(fixed_text, "bad.yaml"); }),
              AllOf(HasSubstr("bad.yaml:" + std::to_string(line) + ": constraints.balance: "),
                    HasSubstr("need a floating base"), HasSubstr("fixed")));
  for (const char* key : {"cop_margin", "min_normal_force", "com_margin"})
    EXPECT_THAT(error_of([&] { parse_text(with_balance(floating, std::string("{") + key + ": -1}"), "bad.yaml"); }),
                AllOf(HasSubstr("bad.yaml:"), HasSubstr(std::string("constraints.balance.") + key), HasSubstr(">= 0")))
        << key;
  EXPECT_THAT(error_of([&] { parse_text(with_balance(floating, "{cop_margin: 0.05}"), "bad.yaml"); }),
              AllOf(HasSubstr("constraints.balance.cop_margin"), HasSubstr("below half the sole's smaller length"),
                    HasSubstr("contacts.feet[0]")));
  EXPECT_THAT(error_of([&] { parse_text(with_balance(floating, "{friction_cone: 1}"), "bad.yaml"); }),
              AllOf(HasSubstr("constraints.balance.friction_cone"), HasSubstr("true or false")));
  EXPECT_THAT(error_of([&] { parse_text(with_balance(floating, "{com_margn: 0.01}"), "bad.yaml"); }),
              AllOf(HasSubstr("constraints.balance.com_margn"), HasSubstr("did you mean 'com_margin'")));
  const std::string robust = floating + "robustness: {rollouts: 2, mass: 0.1}\n";
  const int robustness_line = static_cast<int>(std::count(robust.begin(), robust.end(), '\n'));
  EXPECT_THAT(error_of([&] { parse_text(robust, "bad.yaml"); }),
              AllOf(HasSubstr("bad.yaml:" + std::to_string(robustness_line) + ": robustness: "),
                    HasSubstr("floating base"), HasSubstr("nominal robot only")));
}

TEST(Scenario, EffectiveYamlParsesBackToTheSameScenario) {
  for (const char* name : {"rb1", "rb2"}) {
    const Scenario a = load_scenario(testing::scenario_path(name));
    const Scenario b = parse_scenario(to_yaml(a), "config.yaml", "/");
    EXPECT_EQ(to_yaml(a), to_yaml(b)) << name;
    EXPECT_EQ(a.q0, b.q0);  // bitwise: 17 digits survive the round trip
    EXPECT_EQ(a.tasks[2].target, b.tasks[2].target);
    EXPECT_EQ(b.obstacles.size(), a.obstacles.size());
  }
}

TEST(ScenarioErrors, MissingKeyNamesFileLineAndPath) {
  const std::string text = edited("rb1", "    frame: ee\n", "");
  EXPECT_THAT(error_of([&] { parse_text(text, "bad.yaml"); }),
              AllOf(HasSubstr("bad.yaml:"), HasSubstr("tasks[0].frame"), HasSubstr("missing required key")));
}

TEST(ScenarioErrors, UnknownKeySuggestsTheNearestValidOne) {
  const std::string text = edited("rb1", "  divergence_velocity: 100", "  divergence_velocty: 100");
  EXPECT_THAT(error_of([&] { parse_text(text, "bad.yaml"); }),
              AllOf(HasSubstr("bad.yaml:"), HasSubstr("episode.divergence_velocty"), HasSubstr("unknown key"),
                    HasSubstr("did you mean 'divergence_velocity'")));
  const std::string top = edited("rb1", "seed: 1", "sead: 1");
  EXPECT_THAT(error_of([&] { parse_text(top); }), HasSubstr("did you mean 'seed'"));
}

TEST(ScenarioErrors, WrongTypesSayWhatWasExpected) {
  EXPECT_THAT(error_of([&] { parse_text(edited("rb1", "kp: 70", "kp: seventy")); }),
              AllOf(HasSubstr("tasks[0].kp"), HasSubstr("expected a number, got 'seventy'")));
  EXPECT_THAT(error_of([&] { parse_text(edited("rb1", "target: [-0.001, -0.694, 0.714]", "target: [1, 2]")); }),
              AllOf(HasSubstr("tasks[0].target"), HasSubstr("expected 3 values, got 2")));
  EXPECT_THAT(error_of([&] { parse_text(edited("rb1", "budget: 400", "budget: 4.5")); }),
              AllOf(HasSubstr("optimizer.budget"), HasSubstr("expected an integer")));
  EXPECT_THAT(error_of([&] { parse_text(edited("rb1", "aggregation: integral", "aggregation: mean")); }),
              AllOf(HasSubstr("constraints.aggregation"), HasSubstr("expected max or integral")));
  EXPECT_THAT(error_of([&] { parse_text(edited("rb1", "type: posture", "type: pose")); }),
              AllOf(HasSubstr("tasks[2].type"), HasSubstr("expected cartesian_position, posture, cartesian_orientation or center_of_mass")));
}

TEST(ScenarioErrors, StartOutsideTheBox) {
  const std::string text = edited("rb1", "start: [0, 0, 0, 0, 0, 14,", "start: [0, 0, 0, 0, 0, 15,");
  EXPECT_THAT(error_of([&] { parse_text(text, "bad.yaml"); }),
              AllOf(HasSubstr("bad.yaml"), HasSubstr("optimizer.start"), HasSubstr("outside the search box")));
}

TEST(ScenarioErrors, UnknownFrameJointAndCheckPointAreFoundAgainstTheModel) {
  EXPECT_THAT(error_of([&] { ScenarioModel(parse_text(edited("rb1", "frame: dh_frame_4", "frame: elbow_link"), "bad.yaml")); }),
              AllOf(HasSubstr("bad.yaml"), HasSubstr("tasks[1].frame"), HasSubstr("unknown frame 'elbow_link'"),
                    HasSubstr("dh_frame_4")));
  EXPECT_THAT(error_of([&] {
                ScenarioModel(parse_text(edited("rb1", "check_points: [ee,", "check_points: [tool,"), "bad.yaml"));
              }),
              AllOf(HasSubstr("constraints.obstacle_distance.check_points[0]"), HasSubstr("unknown check point 'tool'")));
  EXPECT_THAT(error_of([&] {
                ScenarioModel(parse_text(edited("rb1", "robot:\n", "robot:\n  actuated_joints: [joint_1, joint_9]\n"),
                                         "bad.yaml"));
              }),
              AllOf(HasSubstr("bad.yaml:22: robot.actuated_joints[1]: "), HasSubstr("joint_9")));
  EXPECT_THAT(error_of([&] {
                ScenarioModel(parse_text(edited("rb1", "robot:\n",
                                                "robot:\n  actuated_joints: [joint_1, joint_2, joint_3, joint_4, "
                                                "joint_5, joint_6]\n")));
              }),
              AllOf(HasSubstr("initial_state.q"), HasSubstr("expected 6 values")));
}

TEST(ScenarioErrors, BadYamlAndMissingFile) {
  EXPECT_THAT(error_of([&] { parse_text("tasks: [\n", "broken.yaml"); }), HasSubstr("broken.yaml:"));
  EXPECT_THAT(error_of([&] { load_scenario("/nonexistent/x.yaml"); }), HasSubstr("/nonexistent/x.yaml"));
}

TEST(EditDistance, Levenshtein) {
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3);
  EXPECT_EQ(edit_distance("", "abc"), 3);
  EXPECT_EQ(edit_distance("seed", "seed"), 0);
}

}  // namespace
}  // namespace safeprio::engine

namespace safeprio::engine {
namespace {

using testing::edited;
using testing::error_of;
using testing::parse_text;

// The obstacle_distance block's link keys (docs/GEOMETRY.md).
TEST(ScenarioLinks, LinksAllNamesNoneAndTheSafeDefault) {
  const std::string from = "check_points: [ee, dh_frame_6, dh_frame_5, dh_frame_4]";
  const Scenario all = parse_text(edited("rb1", from, "links: all"));
  EXPECT_TRUE(all.constraints.all_links);
  EXPECT_TRUE(all.constraints.check_points.empty());
  // No check points and no links: every link (the safe default).
  const Scenario bare = parse_text(edited("rb1", from, ""));
  EXPECT_TRUE(bare.constraints.all_links);
  const Scenario named = parse_text(edited("rb1", from, from + "\n    links: [link_7, link_5]\n    link_clearance: 0.02"));
  EXPECT_EQ(named.constraints.links, (std::vector<std::string>{"link_7", "link_5"}));
  EXPECT_EQ(named.constraints.link_clearance_all_m, 0.02);
  EXPECT_FALSE(named.constraints.all_links);
  const Scenario none = parse_text(edited("rb1", from, from + "\n    links: none"));
  EXPECT_FALSE(none.constraints.has_links());
  // The written scenario parses back to the same.
  for (const Scenario* s : {&all, &named, &none}) EXPECT_EQ(to_yaml(parse_text(to_yaml(*s))), to_yaml(*s));
  EXPECT_NE(error_of([&] { parse_text(edited("rb1", from, "links: []")); })
                .find("constraints.obstacle_distance.links: expected 'all', 'none' or a non-empty list"),
            std::string::npos);
  EXPECT_NE(error_of([&] { parse_text(edited("rb1", from, "links: all\n    link_clearance: -1")); })
                .find("expected a distance >= 0 m"),
            std::string::npos);
  EXPECT_NE(error_of([&] { parse_text(edited("rb1", from, "self_collision: maybe")); })
                .find("self_collision: expected true, false or a mapping"),
            std::string::npos);
}

TEST(ScenarioLinks, ModelResolvesLinksToBodies) {
  const std::string from = "check_points: [ee, dh_frame_6, dh_frame_5, dh_frame_4]";
  const ScenarioModel m(parse_text(edited("rb1", from, from + "\n    links: all")));
  EXPECT_TRUE(m.has_geometry());
  EXPECT_EQ(m.link_bodies().size(), 7u);
  EXPECT_EQ(m.constraint_names().back(), "dist_link_link_7__wall");
  EXPECT_EQ(m.constraint_count(), 14 + 14 + 4 + 7);
  EXPECT_NE(error_of([&] { ScenarioModel(parse_text(edited("rb1", from, "links: [lnk_7]"))); })
                .find("constraints.obstacle_distance.links[0]: unknown link 'lnk_7'"),
            std::string::npos);
}

}  // namespace
}  // namespace safeprio::engine
