// Link-geometry and self-collision constraints in a rollout, culling, and
// the whole-geometry audit (docs/GEOMETRY.md), on the 2-arm toy robot of
// two_arms_support.hpp.
#include "safeprio/engine/rollout/geometry_audit.hpp"
#include "safeprio/engine/rollout/rollout.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "engine/two_arms_support.hpp"

namespace safeprio::engine {
namespace {

constexpr double kDeg = M_PI / 180.0;

ScenarioModel model_of(const std::string& text, bool with_geometry = false) {
  return ScenarioModel(parse_scenario(text, "two_arms.yaml", test::temp_dir()), with_geometry);
}

// A pillar 20 cm from the right shoulder at −30°: the right upper arm sweeps
// through it on its way to −60°; the elbow (40 cm out) and the tip (80 cm)
// pass 17 cm and more from it.
const std::string kPillar =
    "  - {name: pillar, type: box, center: [0.173205, -0.4, 0], half_extents: [0.02, 0.02, 0.3]}\n";
const std::string kSwing = "[0, 0, -60, 0]";

double constraint(const ScenarioModel& m, const RolloutResult& r, const std::string& name) {
  const auto& names = m.constraint_names();
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) throw std::logic_error("no constraint " + name);
  return r.constraints[static_cast<std::size_t>(it - names.begin())];
}

TEST(LinkConstraints, CheckPointsClearWhileALinkPassesThrough) {
  const std::string points = "    check_points: [r_tip, r_fore]\n    clearance: 0.01\n";
  const ScenarioModel only_points = model_of(test::two_arms_scenario(kSwing, kPillar, points));
  Rollout a(only_points);
  const RolloutResult clean = a.run_fixed_alpha(Eigen::VectorXd::Ones(1));
  EXPECT_TRUE(clean.feasible()) << clean.status;
  EXPECT_TRUE(only_points.link_bodies().empty());

  const ScenarioModel with_links =
      model_of(test::two_arms_scenario(kSwing, kPillar, points + "    links: [r_upper]\n    self_collision: false\n"));
  ASSERT_EQ(with_links.constraint_names().back(), "dist_link_r_upper__pillar");
  Rollout b(with_links);
  const RolloutResult violated = b.run_fixed_alpha(Eigen::VectorXd::Ones(1));
  EXPECT_EQ(violated.violated_count(), 1);
  EXPECT_GT(constraint(with_links, violated, "dist_link_r_upper__pillar"), 0.0);
  // The check points' values are the same in both: the link rows only add.
  for (const char* name : {"dist_r_tip__pillar", "dist_r_fore__pillar"})
    EXPECT_EQ(constraint(only_points, clean, name), constraint(with_links, violated, name));
}

TEST(LinkConstraints, ObstacleDistanceWithoutCheckPointsConstrainsEveryLink) {
  const ScenarioModel m = model_of(test::two_arms_scenario(kSwing, kPillar, "    clearance: 0.02\n"));
  EXPECT_EQ(m.link_labels(), (std::vector<std::string>{"l_upper", "l_fore", "r_upper", "r_fore"}));
  EXPECT_TRUE(m.unchecked_links().empty());
  EXPECT_EQ(m.constraints().row_clearances_m()(0), 0.02);
  // Each link-obstacle constraint is of the family link_distance, and only those.
  const auto& families = m.constraints().families();
  ASSERT_EQ(families.size(), m.constraint_names().size());
  EXPECT_EQ(std::count(families.begin(), families.end(), "link_distance"), 4);
  for (std::size_t i = 0; i < families.size(); ++i)
    EXPECT_EQ(families[i] == "link_distance", m.constraint_names()[i].rfind("dist_link_", 0) == 0)
        << m.constraint_names()[i];
  Rollout r(m);
  EXPECT_FALSE(r.run_fixed_alpha(Eigen::VectorXd::Ones(1)).feasible());
}

TEST(LinkConstraints, PerLinkClearanceAndBadNames) {
  const ScenarioModel m = model_of(test::two_arms_scenario(
      kSwing, kPillar, "    links: all\n    clearance: 0.02\n    link_clearance: {r_tip: 0.05}\n"));
  // r_tip is merged into r_fore's body: its clearance is that body's.
  EXPECT_EQ(m.constraints().row_clearances_m()(3), 0.05);
  EXPECT_EQ(m.constraints().row_clearances_m()(2), 0.02);
  auto error = [](const std::string& block) {
    try {
      model_of(test::two_arms_scenario(kSwing, kPillar, block));
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(error("    links: [r_uper]\n").find("links[0]: unknown link 'r_uper'"), std::string::npos);
  EXPECT_NE(error("    links: [torso]\n").find("fixed base"), std::string::npos);
  EXPECT_NE(error("    links: [r_upper]\n    link_clearance: {l_fore: 0.1}\n").find("not among the constrained"),
            std::string::npos);
}

TEST(LinkConstraints, CullingGivesBitwiseTheSameConstraints) {
  for (const char* aggregation : {"integral", "max"}) {
    const ScenarioModel m = model_of(test::two_arms_scenario(
        "[30, -50, -60, 40]", kPillar + "  - {name: ball, type: sphere, center: [0.5, 0.5, 0], radius: 0.05}\n",
        "    links: all\n    clearance: 0.01\n    self_collision: true\n", aggregation, "4"));
    Rollout culled(m), exact(m);
    RolloutOptions no_cull;
    no_cull.cull_geometry = false;
    const RolloutResult a = culled.run_fixed_alpha(Eigen::VectorXd::Ones(1));
    const RolloutResult b = exact.run_fixed_alpha(Eigen::VectorXd::Ones(1), no_cull);
    ASSERT_EQ(a.constraints.size(), b.constraints.size());
    for (std::size_t i = 0; i < a.constraints.size(); ++i)
      EXPECT_EQ(a.constraints[i], b.constraints[i]) << aggregation << " " << m.constraint_names()[i];
    EXPECT_EQ(a.fitness, b.fitness);
    EXPECT_GT(culled.world().culled_pairs(), 0) << aggregation;
    EXPECT_EQ(exact.world().culled_pairs(), 0);
    EXPECT_LT(culled.world().measured_pairs(), exact.world().measured_pairs());
  }
}

TEST(SelfCollision, PairsExcludeParentChildContactAtStartAndTheListed) {
  const std::string obstacle = "  - {name: floor, type: plane, normal: [0, 0, 1], offset: -1}\n";
  const ScenarioModel m =
      model_of(test::two_arms_scenario("[0, -90, 0, 90]", obstacle, "    links: none\n    self_collision: true\n"));
  EXPECT_EQ(m.self_labels(), (std::vector<std::string>{"torso__l_fore", "torso__r_fore", "l_upper__r_upper",
                                                      "l_upper__r_fore", "l_fore__r_upper", "l_fore__r_fore"}));
  const auto& families = m.constraints().families();
  EXPECT_EQ(std::vector<std::string>(families.end() - 6, families.end()), std::vector<std::string>(6, "self_distance"));
  const ScenarioModel listed = model_of(test::two_arms_scenario(
      "[0, -90, 0, 90]", obstacle, "    links: none\n    self_collision: {exclude: [[r_tip, l_fore]]}\n"));
  EXPECT_EQ(listed.self_labels().size(), 5u);
  EXPECT_EQ(std::count(listed.self_labels().begin(), listed.self_labels().end(), "l_fore__r_fore"), 0);
  // Starting with the forearms crossed (4 cm deep), that pair is in contact at q0: excluded.
  const ScenarioModel crossed = model_of(test::two_arms_scenario("[0, -90, 0, 90]", obstacle,
                                                                 "    links: none\n    self_collision: true\n",
                                                                 "integral", "15", "[0, -90, 0, 90]"));
  EXPECT_EQ(crossed.self_labels().size(), 5u);
}

// Not given, self-collision is on where links are constrained on a robot
// that branches into two arms, off on a serial arm; config.yaml (to_yaml of
// the model's scenario) states the outcome, so a reload does not depend on it.
TEST(SelfCollision, OnByDefaultForTheLinksOfAMultiArmRobotOnly) {
  const std::string obstacle = "  - {name: floor, type: plane, normal: [0, 0, 1], offset: -1}\n";
  const ScenarioModel two_arms = model_of(test::two_arms_scenario("[0, -90, 0, 90]", obstacle, "    links: all\n"));
  EXPECT_EQ(two_arms.scenario().constraints.self_collision, std::optional<bool>(true));
  EXPECT_EQ(two_arms.self_labels().size(), 6u);
  const ScenarioModel reloaded(parse_scenario(to_yaml(two_arms.scenario()), "config.yaml", test::temp_dir()));
  EXPECT_EQ(reloaded.self_labels(), two_arms.self_labels());

  const ScenarioModel off =
      model_of(test::two_arms_scenario("[0, -90, 0, 90]", obstacle, "    links: all\n    self_collision: false\n"));
  EXPECT_TRUE(off.self_labels().empty());
  EXPECT_NE(to_yaml(off.scenario()).find("self_collision: false"), std::string::npos);
  // Check points only: no link geometry, no self pairs.
  const ScenarioModel points =
      model_of(test::two_arms_scenario("[0, -90, 0, 90]", obstacle, "    check_points: [r_tip]\n"));
  EXPECT_EQ(points.scenario().constraints.self_collision, std::optional<bool>(false));
  EXPECT_TRUE(points.self_labels().empty());
  // A serial arm (the KUKA LWR of RB1) with every link constrained.
  const ScenarioModel serial(load_scenario(SAFEPRIO_SOURCE_DIR "/assets/scenarios/rb1_geometry.yaml"));
  EXPECT_EQ(serial.scenario().constraints.self_collision, std::optional<bool>(false));
  EXPECT_TRUE(serial.self_labels().empty());
}

TEST(SelfCollision, TwoBoxesOfTheTwoArmRobotViolateIt) {
  const std::string obstacle = "  - {name: floor, type: plane, normal: [0, 0, 1], offset: -1}\n";
  const ScenarioModel m = model_of(test::two_arms_scenario(
      "[0, -90, 0, 90]", obstacle, "    links: none\n    self_collision: {clearance: 0.01}\n"));
  Rollout r(m);
  RolloutOptions record;
  record.record_stride = 10;
  const RolloutResult result = r.run_fixed_alpha(Eigen::VectorXd::Ones(1), record);
  EXPECT_GT(constraint(m, result, "dist_self_l_fore__r_fore"), 0.0);
  EXPECT_EQ(result.violated_count(), 1);
  // The recorded distance reaches the closed form of the end pose, −4 cm,
  // as both elbows settle at ∓90°.
  const std::size_t column = result.series.column("dist_self_l_fore__r_fore");
  EXPECT_NEAR(result.series.at(result.series.rows() - 1, column), -0.04, 2e-3);
  const ScenarioModel off = model_of(test::two_arms_scenario("[0, -90, 0, 90]", obstacle, "    links: none\n"
                                                                                          "    check_points: [r_tip]\n"));
  EXPECT_TRUE(off.self_pairs().empty());
}

// The audit's closest approach against the hand-computed one: the right
// arm's links against the plane y = −0.45. With the arm straight at angle
// θ ≤ 0 (elbow φ), a link's lowest corner is at
//   upper: y = −0.3 + 0.4 sin θ − 0.02 cos θ
//   fore:  y = −0.3 + 0.4 sin θ + 0.4 sin(θ+φ) − 0.02 cos(θ+φ).
TEST(GeometryAudit, ClosestApproachMatchesTheHandComputedOne) {
  const std::string plane = "  - {name: plane, type: plane, normal: [0, 1, 0], offset: -0.45}\n";
  {
    // Holding q = 0: every distance is constant; the closest approach is the start's.
    const ScenarioModel m = model_of(test::two_arms_scenario("[0, 0, 0, 0]", plane, "    check_points: [r_tip]\n"), true);
    const GeometryAudit audit = audit_geometry(m, Eigen::VectorXd::Constant(2, 14.0));
    ASSERT_EQ(audit.obstacles.size(), 5u);  // the torso and four links
    EXPECT_EQ(audit.obstacles[0].link, "torso");
    EXPECT_NEAR(audit.obstacles[0].distance_m, 0.45 - 0.2, 1e-9);
    EXPECT_NEAR(audit.obstacles[3].distance_m, 0.45 - 0.32, 1e-9);
    EXPECT_EQ(audit.obstacles[3].link, "r_upper");
    EXPECT_EQ(audit.obstacles[3].time_s, 0.0);
    EXPECT_FALSE(audit.touches());
    EXPECT_EQ(audit.states, 3001);
  }
  // Under-damped swing to −40°: the arm overshoots, then comes back.
  const ScenarioModel m = model_of(test::two_arms_scenario("[0, 0, -40, 0]", plane, "    check_points: [r_tip]\n",
                                                           "integral", "3"),
                                   true);
  const GeometryAudit audit = audit_geometry(m, Eigen::VectorXd::Constant(2, 14.0));
  Rollout rollout(m);
  RolloutOptions every;
  every.record_stride = 1;
  const RolloutResult r = rollout.run(Eigen::VectorXd::Constant(2, 14.0), every);
  const auto& t = r.series;
  double upper = 1e9, fore = 1e9, fore_time = -1.0;
  for (std::size_t row = 0; row < t.rows(); ++row) {
    const double th = t.at(row, t.column("q_r_shoulder")), ph = t.at(row, t.column("q_r_elbow"));
    upper = std::min(upper, 0.15 + 0.4 * std::sin(th) - 0.02 * std::cos(th));
    const double f = 0.15 + 0.4 * std::sin(th) + 0.4 * std::sin(th + ph) - 0.02 * std::cos(th + ph);
    if (f < fore) {
      fore = f;
      fore_time = t.at(row, 0);
    }
  }
  EXPECT_NEAR(audit.obstacles[3].distance_m, upper, 1e-9);
  EXPECT_NEAR(audit.obstacles[4].distance_m, fore, 1e-9);
  EXPECT_NEAR(audit.obstacles[4].time_s, fore_time, 1e-9);
  EXPECT_GT(fore_time, 0.3);
  EXPECT_LT(fore_time, 2.9);  // the overshoot, not the end
  // −40° puts the forearm's corner at 0.15 − 0.8 sin 40° − … < 0: it touches.
  EXPECT_LT(fore, 0.0);
  EXPECT_TRUE(audit.touches());
  EXPECT_NE(audit.summary().find("GEOMETRY TOUCHES: closest r_fore to plane"), std::string::npos) << audit.summary();
  EXPECT_EQ(audit.json()["obstacles"][4]["touches"], true);
  // Without geometry loaded the audit refuses.
  EXPECT_THROW(audit_geometry(model_of(test::two_arms_scenario("[0, 0, 0, 0]", plane, "    check_points: [r_tip]\n")),
                              Eigen::VectorXd::Constant(2, 14.0)),
               std::invalid_argument);
}

}  // namespace
}  // namespace safeprio::engine
