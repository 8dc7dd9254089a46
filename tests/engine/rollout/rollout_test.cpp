#include "safeprio/engine/rollout/rollout.hpp"

#include "engine/scenario_support.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace safeprio::engine {
namespace {

using testing::edited;
using testing::parse_text;

const ScenarioModel& rb(const std::string& name) {
  static const ScenarioModel rb1(load_scenario(testing::scenario_path("rb1")));
  static const ScenarioModel rb2(load_scenario(testing::scenario_path("rb2")));
  return name == "rb1" ? rb1 : rb2;
}

TEST(Rollout, ConstraintCountsAreThePapers) {
  EXPECT_EQ(rb("rb1").constraint_count(), 32);  // 14 joint + 14 torque + 4 distance
  EXPECT_EQ(rb("rb2").constraint_count(), 50);  // + 14 velocity + 4 more distances
  EXPECT_EQ(rb("rb1").constraint_names()[0], "q_lower_joint_1");
  EXPECT_EQ(rb("rb2").constraint_names().back(), "dist_dh_frame_4__wall_2");
}

TEST(Rollout, StartPointsOfRb1AndRb2AreFeasible) {
  for (const char* name : {"rb1", "rb2"}) {
    Rollout rollout(rb(name));
    const RolloutResult r = rollout.run(rb(name).scenario().optimizer.start);
    EXPECT_TRUE(r.status.empty()) << name << ": " << r.status;
    EXPECT_EQ(r.steps, 20000);
    EXPECT_EQ(r.violated_count(), 0) << name;
    for (std::size_t i = 0; i < r.constraints.size(); ++i)
      EXPECT_EQ(r.constraints[i], 0.0) << name << " " << rb(name).constraint_names()[i];  // integral of max(0, g)
    // Both terms are sums of non-negative samples scaled into [0, 1].
    EXPECT_LT(r.fitness, 0.0);
    EXPECT_GT(r.fitness, -1.0);
    RecordProperty(std::string(name) + "_start_fitness", std::to_string(r.fitness));
  }
}

TEST(Rollout, StartFitnessMatchesTheRecordedSeries) {
  // Recompute φ from the recorded columns with the authors' formula:
  // φ = −(min(Σ‖x − x*‖₁, 4000)/4000 + min(Σ‖u‖², 1e7)/1e7)/2 every 10th step.
  Rollout rollout(rb("rb1"));
  const RolloutResult r = rollout.run(rb("rb1").scenario().optimizer.start, {false, 10});
  ASSERT_EQ(r.series.rows(), 2000u);
  const Eigen::Vector3d goal(-0.001, -0.694, 0.714);
  double e = 0, effort = 0;
  for (std::size_t row = 0; row < r.series.rows(); ++row) {
    for (int a = 0; a < 3; ++a)
      e += std::abs(r.series.at(row, r.series.column(std::string("pos_ee_") + "xyz"[a])) - goal(a));
    for (int j = 1; j <= 7; ++j) effort += std::pow(r.series.at(row, r.series.column("u_joint_" + std::to_string(j))), 2);
  }
  const double phi = -(std::min(e, 4000.0) / 4000 + std::min(effort, 1e7) / 1e7) / 2;
  EXPECT_NEAR(r.fitness, phi, 1e-12 * std::abs(phi));
  EXPECT_EQ(r.series.at(0, r.series.column("alpha_elbow")), control::authors_sigmoid(14.0));
  EXPECT_EQ(r.series.at(0, r.series.column("alpha_end_effector")), 0.0);
}

TEST(Rollout, EndEffectorTaskAloneReachesAFreeSpaceTargetWithinFiveSeconds) {
  // Only the end-effector task at α = 1, no obstacles; critically damped
  // gains (K_p = 100, K_d = 20: poles at −10 /s) — the RB gains have a slow
  // pole at −0.64 /s and would need ~12 s for 1 mm.
  Scenario s = parse_text(edited("rb1", "target: [-0.001, -0.694, 0.714]\n    kp: 70\n    kd: 110",
                                 "target: [0.35, 0.25, 0.55]\n    kp: 100\n    kd: 20"));
  s.episode.duration_s = 5.0;
  s.obstacles.clear();
  s.constraints.check_points.clear();
  const ScenarioModel model(std::move(s));
  Rollout rollout(model);
  const RolloutResult r = rollout.run_fixed_alpha(Eigen::Vector3d(1, 0, 0), {false, 100});
  ASSERT_TRUE(r.status.empty()) << r.status;
  const std::size_t last = r.series.rows() - 1;
  EXPECT_NEAR(r.series.at(last, 0), 4.9, 1e-12);
  const double error = r.series.at(last, r.series.column("err_end_effector"));
  RecordProperty("final_error_m", std::to_string(error));
  EXPECT_LT(error, 1e-3);
  // And it is the controller, not luck: halfway the error is still far larger.
  EXPECT_GT(r.series.at(5, r.series.column("err_end_effector")), 10 * error);
}

TEST(Rollout, DivergenceEndsTheRolloutWithAStatusAndNoThrow) {
  // Gains far beyond what a 1 ms step can integrate make the simulation blow up.
  Scenario s = parse_text(edited("rb1", "kp: 70\n    kd: 110", "kp: 1.0e+9\n    kd: 1.0e+5"));
  const ScenarioModel model(std::move(s));
  Rollout rollout(model);
  Eigen::VectorXd params = model.scenario().optimizer.start;
  params.head(5).setConstant(14.0);
  const RolloutResult r = rollout.run(params);
  EXPECT_TRUE(r.diverged);
  EXPECT_NE(r.status.find("diverged at t ="), std::string::npos) << r.status;
  EXPECT_LT(r.steps, 20000);
  EXPECT_EQ(r.violated_count(), model.constraint_count());
  EXPECT_EQ(r.constraints[0], kDivergedViolation);
  EXPECT_EQ(r.fitness, -1.0);  // the worst the clipped terms allow
  // The worker is reusable afterwards and gives the feasible start again.
  EXPECT_EQ(rollout.run(model.scenario().optimizer.start).violated_count(), 0);
}

TEST(Rollout, StopAtFirstViolationGivesLowerBoundsAndSavesSteps) {
  const ScenarioModel& model = rb("rb1");
  Rollout rollout(model);
  Eigen::VectorXd params = Eigen::VectorXd::Constant(15, 14.0);  // every task fully on
  const RolloutResult full = rollout.run(params);
  ASSERT_GT(full.violated_count(), 0) << "fixture must be infeasible";
  const RolloutResult stopped = rollout.run(params, {true, 0});
  EXPECT_NE(stopped.status.find("stopped at first violation"), std::string::npos);
  EXPECT_FALSE(stopped.fitness_computed);
  EXPECT_LT(stopped.steps, full.steps);
  EXPECT_GT(stopped.violated_count(), 0);
  for (std::size_t i = 0; i < full.constraints.size(); ++i) {
    if (full.diverged) break;
    EXPECT_LE(stopped.constraints[i], full.constraints[i]) << model.constraint_names()[i];
  }
  RecordProperty("stopped_steps", std::to_string(stopped.steps));
  RecordProperty("full_steps", std::to_string(full.steps));
}

TEST(Rollout, BitwiseRepeatableAcrossWorkersAndAfterOtherRollouts) {
  const ScenarioModel& model = rb("rb2");
  Rollout a(model), b(model);
  Eigen::VectorXd params = model.scenario().optimizer.start;
  params(0) = 3.0;
  params(12) = -2.5;
  const RolloutResult first = a.run(params);
  b.run(Eigen::VectorXd::Constant(15, 7.0));  // dirty the second worker
  const RolloutResult second = b.run(params);
  EXPECT_EQ(first.fitness, second.fitness);
  EXPECT_EQ(first.constraints, second.constraints);
  EXPECT_EQ(first.steps, second.steps);
}

TEST(Rollout, MaxAggregationIsTheSignedWorstCase) {
  Scenario s = load_scenario(testing::scenario_path("rb1"));
  s.constraints.aggregation = Aggregation::kMax;
  const ScenarioModel model(std::move(s));
  Rollout rollout(model);
  const RolloutResult r = rollout.run(model.scenario().optimizer.start, {false, 10});
  ASSERT_EQ(r.violated_count(), 0);
  // Torque upper bound of joint 2: max_t u_2(t) − 320 over the sampled steps.
  double worst = -std::numeric_limits<double>::infinity();
  for (std::size_t row = 0; row < r.series.rows(); ++row) worst = std::max(worst, r.series.at(row, r.series.column("u_joint_2")));
  const auto& names = model.constraint_names();
  const auto at = std::find(names.begin(), names.end(), "tau_upper_joint_2") - names.begin();
  EXPECT_EQ(r.constraints[static_cast<std::size_t>(at)], worst - 320.0);
  for (double g : r.constraints) EXPECT_LT(g, 0.0);
}

// The disturbances' force is a series column (push_fx, push_fy, push_fz,
// world N): the sum of the pushes acting on the step from each row. A
// fixed base without disturbances records no such columns.
TEST(Rollout, TheDisturbancesForceIsRecordedSummedOverThePushesActing) {
  const std::string text = testing::short_rb("rb1", "0.1");
  const ScenarioModel short_rb1(parse_text(text));
  const RolloutResult plain = Rollout(short_rb1).run(short_rb1.scenario().optimizer.start, {false, 1});
  for (const auto& c : plain.series.columns) EXPECT_NE(c.rfind("push_", 0), 0u) << c;
  // Two pushes on link_4: [0.02, 0.06) s and [0.04, 0.08) s, overlapping on [0.04, 0.06).
  const ScenarioModel pushed(parse_text(
      text +
      "disturbances:\n"
      "  - {link: link_4, force: [1, -2, 0.5], start: 0.02, duration: 0.04}\n"
      "  - {link: link_4, force: [0.25, 3, 0], start: 0.04, duration: 0.04}\n"));
  const RolloutResult r = Rollout(pushed).run(pushed.scenario().optimizer.start, {false, 1});
  ASSERT_EQ(r.series.rows(), 100u);
  const std::size_t fx = r.series.column("push_fx");
  EXPECT_EQ(r.series.column("push_fz"), fx + 2);
  for (std::size_t k = 0; k < r.series.rows(); ++k) {
    const bool first = k >= 20 && k < 60, second = k >= 40 && k < 80;
    const Eigen::Vector3d expected = (first ? Eigen::Vector3d(1, -2, 0.5) : Eigen::Vector3d::Zero()) +
                                     (second ? Eigen::Vector3d(0.25, 3, 0) : Eigen::Vector3d::Zero());
    for (int a = 0; a < 3; ++a) EXPECT_EQ(r.series.at(k, fx + static_cast<std::size_t>(a)), expected(a)) << "step " << k;
  }
}

TEST(Rollout, RejectsBadParameters) {
  Rollout rollout(rb("rb1"));
  EXPECT_THROW(rollout.run(Eigen::VectorXd::Zero(14)), std::invalid_argument);
}

}  // namespace
}  // namespace safeprio::engine
