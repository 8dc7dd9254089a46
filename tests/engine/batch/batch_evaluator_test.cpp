#include "safeprio/engine/batch/batch_evaluator.hpp"

#include "engine/batch/batch_test_support.hpp"
#include "engine/scenario_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <thread>

namespace safeprio::engine {
namespace {

std::shared_ptr<const ScenarioModel> short_rb2() {
  return std::make_shared<const ScenarioModel>(testing::parse_text(testing::short_rb("rb2", "2")));
}

/// Candidates in RB1/RB2's parameter box [-14, 14]^n.
std::vector<Eigen::VectorXd> random_candidates(int count, int n) {
  return testing::random_candidates(count, n, -14.0, 14.0, 42);
}

TEST(RolloutProblem, FlipsTheSignOnceAndReportsStatus) {
  const auto model = short_rb2();
  const RolloutProblem problem(*model);
  EXPECT_EQ(problem.dimension(), 15);
  EXPECT_EQ(problem.constraint_count(), 50);
  const Eigen::VectorXd start = model->scenario().optimizer.start;
  const optimize::Evaluation e = problem.evaluate(start, optimize::EvaluationMode::kFull);
  const RolloutResult r = problem.rollout(start, {});
  EXPECT_EQ(e.f, -r.fitness);
  EXPECT_EQ(e.g, r.constraints);
  EXPECT_TRUE(e.feasible());
}

TEST(RolloutProblem, ConstraintsFirstSkipsTheObjectiveOfInfeasiblePoints) {
  Scenario s = testing::parse_text(testing::short_rb("rb2", "2"));
  s.constraints.torque_limits.setConstant(1.0);  // gravity alone violates these at t = 0
  const ScenarioModel model(std::move(s));
  const RolloutProblem problem(model);
  const optimize::Evaluation e =
      problem.evaluate(problem.model().scenario().optimizer.start, optimize::EvaluationMode::kConstraintsFirst);
  ASSERT_FALSE(e.feasible());
  EXPECT_FALSE(e.objective_evaluated);
  EXPECT_TRUE(std::isnan(e.f));
}

TEST(BatchEvaluator, OneAndTwoThreadsGiveBitwiseIdenticalEvaluations) {
  const auto model = short_rb2();
  const RolloutProblem problem(*model);
  const auto candidates = random_candidates(6, 15);
  const BatchEvaluator one(problem, 1), two(problem, 2);
  for (auto mode : {optimize::EvaluationMode::kFull, optimize::EvaluationMode::kConstraintsFirst}) {
    const auto a = one.evaluate(candidates, mode);
    const auto b = two.evaluate(candidates, mode);
    ASSERT_EQ(a.size(), candidates.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(std::isnan(a[i].f), std::isnan(b[i].f)) << i;
      if (!std::isnan(a[i].f)) {
        EXPECT_EQ(a[i].f, b[i].f) << i;
      }
      EXPECT_EQ(a[i].g, b[i].g) << i;
      EXPECT_EQ(a[i].status, b[i].status) << i;
    }
  }
  EXPECT_EQ(two.threads(), 2);
  EXPECT_EQ(two.concurrency(), 2);  // no remote slots
}

TEST(BatchEvaluator, CancelStopsStartingCandidates) {
  const auto model = short_rb2();
  const RolloutProblem problem(*model);
  const auto candidates = random_candidates(4, 15);
  for (int threads : {1, 2}) {
    const BatchEvaluator batch(problem, threads);
    const long before = problem.simulated_steps();
    const std::atomic<bool> cancelled{true};
    EXPECT_THROW(batch.evaluate(candidates, optimize::EvaluationMode::kFull, &cancelled), EvaluationCancelled);
    EXPECT_EQ(problem.simulated_steps(), before) << "no candidate starts once cancelled";
    // A flag that stays false changes nothing.
    const std::atomic<bool> running{false};
    const auto a = batch.evaluate(candidates, optimize::EvaluationMode::kFull, &running);
    const auto b = batch.evaluate(candidates, optimize::EvaluationMode::kFull);
    for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].g, b[i].g) << i;
  }
}

TEST(BatchEvaluator, ThreadCountZeroMeansEveryCore) {
  EXPECT_EQ(resolve_thread_count(3), 3);
  EXPECT_EQ(resolve_thread_count(0), static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  EXPECT_EQ(resolve_thread_count(-1), resolve_thread_count(0));
}

}  // namespace
}  // namespace safeprio::engine
