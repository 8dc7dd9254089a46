// The paper's humanoid experiments E1/E2 (assets/scenarios/icub_e*.yaml) on
// the project's iCub upper body, and E1 on the full iCub v2.5 description
// (icub_e1_real.yaml) when ../shared/real-models/icub is present.
#include "safeprio/engine/batch/rollout_problem.hpp"
#include "safeprio/engine/rollout/rollout.hpp"

#include "engine/engine_test_support.hpp"
#include "engine/scenario_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

namespace safeprio::engine {
namespace {

const ScenarioModel& scenario(const std::string& name) {
  static const ScenarioModel e1(load_scenario(testing::scenario_path("icub_e1")));
  static const ScenarioModel e2(load_scenario(testing::scenario_path("icub_e2")));
  return name == "icub_e1" ? e1 : e2;
}

TEST(IcubScenarios, ConstraintAndParameterCountsAreThePapers) {
  EXPECT_EQ(scenario("icub_e1").dof(), 17);
  EXPECT_EQ(scenario("icub_e1").constraint_count(), 73);  // 34 joint + 34 torque + 5 distance
  EXPECT_EQ(scenario("icub_e2").constraint_count(), 77);  // + 4 left-arm check points
  EXPECT_EQ(scenario("icub_e1").scenario().parameter_count(), 15);
  EXPECT_EQ(scenario("icub_e2").scenario().parameter_count(), 25);
  for (const char* name : {"icub_e1", "icub_e2"}) {
    const Scenario& s = scenario(name).scenario();
    const RobotModel& robot = scenario(name).robot();
    EXPECT_EQ(s.optimizer.algorithm, "cmaes11-constrained");
    EXPECT_EQ(s.repetitions, 25);
    EXPECT_EQ(s.fitness.stride, 100);
    EXPECT_EQ(s.constraints.sample_stride, 10);
    // The start state is the posture target and inside every limit.
    EXPECT_EQ(s.q0, s.tasks.back().target);
    for (int i = 0; i < 17; ++i) {
      EXPECT_GE(s.q0[i], robot.body(i).limits.lower) << robot.joint_names()[i];
      EXPECT_LE(s.q0[i], robot.body(i).limits.upper) << robot.joint_names()[i];
    }
  }
  EXPECT_EQ(scenario("icub_e2").scenario().fitness.terms[0].tasks,
            (std::vector<std::string>{"right_hand", "left_hand"}));
}

TEST(IcubScenarios, StartPointsAreFeasibleAndTheirFitnessIsInsideTheClip) {
  for (const char* name : {"icub_e1", "icub_e2"}) {
    Rollout rollout(scenario(name));
    const RolloutResult r = rollout.run(scenario(name).scenario().optimizer.start);
    EXPECT_TRUE(r.status.empty()) << name << ": " << r.status;
    EXPECT_EQ(r.steps, 20000);
    EXPECT_EQ(r.violated_count(), 0) << name;
    // Neither term saturates at the start (the point of the 0.1 s fitness stride).
    EXPECT_GT(r.fitness, -1.0) << name;
    EXPECT_LT(r.fitness, -0.1) << name;
    std::printf("%s start: phi = %.6f\n", name, r.fitness);
  }
}

TEST(IcubScenarios, E1OnTheFullIcubDescriptionAgreesWithTheProjectsModel) {
  if (!std::filesystem::exists(test::icub_dir() + "/model.urdf"))
    GTEST_SKIP() << "no iCub model at " << test::icub_dir() << " (../shared/real-models/icub is absent)";
  std::string text = testing::read_text(testing::scenario_path("icub_e1_real"));
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"../robots/icub_v2_5/model.urdf", test::icub_dir() + "/model.urdf"},
                                 {"{iCub: ../robots/icub_v2_5}", "{iCub: " + test::icub_dir() + "}"}}) {
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  }
  const ScenarioModel real(testing::parse_text(text, "icub_e1_real.yaml"));
  ASSERT_EQ(real.dof(), 17);
  EXPECT_EQ(real.constraint_count(), 73);
  EXPECT_EQ(real.constraint_names(), scenario("icub_e1").constraint_names());
  // A few evaluations: the start and two perturbed candidates, on both models.
  Rollout on_real(real), on_ours(scenario("icub_e1"));
  Eigen::VectorXd x = real.scenario().optimizer.start;
  for (int trial = 0; trial < 3; ++trial) {
    if (trial > 0)
      for (int k = 0; k < x.size(); ++k) x[k] = std::clamp(x[k] + 2.8 * std::sin(7.0 * k + trial), -14.0, 14.0);
    const RolloutResult a = on_real.run(x, {false, 0});
    const RolloutResult b = on_ours.run(x, {false, 0});
    EXPECT_EQ(a.steps, b.steps) << trial;
    EXPECT_NEAR(a.fitness, b.fitness, 1e-6) << trial;
    ASSERT_EQ(a.constraints.size(), b.constraints.size());
    for (std::size_t i = 0; i < a.constraints.size(); ++i)
      EXPECT_NEAR(a.constraints[i], b.constraints[i], 1e-6 + 1e-6 * std::abs(b.constraints[i])) << real.constraint_names()[i];
    std::printf("trial %d: phi real %.9f, ours %.9f, violated %d / %d\n", trial, a.fitness, b.fitness,
                a.violated_count(), b.violated_count());
  }
}

// icub_e1_robust.yaml (docs/ROBUSTNESS.md) is E1 with a robustness section,
// one repetition and a budget counted in candidates; nothing else differs,
// and E1's start is feasible on all 8 of its rollouts (the robust (1+1)
// needs a feasible start).
TEST(IcubScenarios, E1RobustIsE1WithARobustnessSectionAndItsStartIsFeasibleOnEveryRollout) {
  const ScenarioModel robust(load_scenario(testing::scenario_path("icub_e1_robust")));
  const Scenario& r = robust.scenario();
  ASSERT_TRUE(r.robustness.present);
  EXPECT_EQ(r.robustness.rollouts, 8);
  EXPECT_EQ(r.repetitions, 1);
  EXPECT_EQ(r.optimizer.budget * r.robustness.rollouts, 1000);
  Scenario as_e1 = r;
  const Scenario& e1 = scenario("icub_e1").scenario();
  as_e1.name = e1.name;
  as_e1.optimizer.budget = e1.optimizer.budget;
  as_e1.repetitions = e1.repetitions;
  as_e1.robustness = e1.robustness;
  EXPECT_EQ(to_yaml(as_e1), to_yaml(e1));

  const RolloutProblem problem(robust);
  ASSERT_EQ(problem.rollouts(), 8);
  const Eigen::VectorXd& start = r.optimizer.start;
  for (int k = 0; k < problem.rollouts(); ++k) {
    const RolloutResult each = problem.rollout(k, start, {});
    EXPECT_TRUE(each.status.empty()) << "rollout " << k << ": " << each.status;
    EXPECT_EQ(each.violated_count(), 0) << "rollout " << k;
  }
  EXPECT_TRUE(problem.evaluate(start, optimize::EvaluationMode::kFull).feasible());
}

}  // namespace
}  // namespace safeprio::engine
