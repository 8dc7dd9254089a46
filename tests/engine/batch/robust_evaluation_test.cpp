// Robust evaluation (domain randomization): K rollouts per candidate,
// constraints as their worst case, the fitness aggregated; equal to the
// nominal problem when nothing is perturbed; bitwise the same for 1 and 2
// threads, with and without the constraints-first early stop.
#include "safeprio/engine/batch/batch_evaluator.hpp"
#include "safeprio/engine/batch/robust_aggregation.hpp"

#include "engine/batch/batch_test_support.hpp"
#include "engine/scenario_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace safeprio::engine {
namespace {

std::string short_rb1(const std::string& robustness) {
  std::string text = testing::short_rb("rb1", "0.5");
  if (!robustness.empty()) text += "robustness: " + robustness + "\n";
  return text;
}

/// Candidates in RB1/RB2's parameter box [-14, 14]^n.
std::vector<Eigen::VectorXd> random_candidates(int count, int n) {
  return testing::random_candidates(count, n, -14.0, 14.0, 7);
}

RolloutResult result(std::vector<double> g, double fitness, bool computed = true, std::string status = {}) {
  RolloutResult r;
  r.constraints = std::move(g);
  r.fitness = fitness;
  r.fitness_computed = computed;
  r.status = std::move(status);
  return r;
}

TEST(RobustAggregation, WorstCaseConstraintsAndTheFitnessAggregates) {
  const std::vector<RolloutResult> rollouts = {result({-1.0, 0.0, -3.0}, -0.2), result({-2.0, -0.5, -1.0}, -0.6),
                                               result({-0.5, -1.0, -2.0}, -0.1), result({-4.0, -0.25, -0.5}, -0.3)};
  using optimize::EvaluationMode;
  const optimize::Evaluation mean = aggregate_rollouts(rollouts, 4, FitnessAggregation::kMean, 0.5, EvaluationMode::kFull);
  EXPECT_EQ(mean.g, (std::vector<double>{-0.5, 0.0, -0.5}));
  EXPECT_TRUE(mean.feasible());
  EXPECT_DOUBLE_EQ(mean.f, 0.3);  // −(−0.2 − 0.6 − 0.1 − 0.3)/4
  // Sorted φ: −0.6, −0.3, −0.2, −0.1.
  EXPECT_EQ(aggregate_rollouts(rollouts, 4, FitnessAggregation::kQuantile, 0.5, EvaluationMode::kFull).f, 0.3);
  EXPECT_EQ(aggregate_rollouts(rollouts, 4, FitnessAggregation::kQuantile, 0.25, EvaluationMode::kFull).f, 0.6);
  EXPECT_EQ(aggregate_rollouts(rollouts, 4, FitnessAggregation::kQuantile, 1.0, EvaluationMode::kFull).f, 0.1);
  EXPECT_DOUBLE_EQ(aggregate_rollouts(rollouts, 4, FitnessAggregation::kCvar, 0.5, EvaluationMode::kFull).f, 0.45);
  EXPECT_DOUBLE_EQ(aggregate_rollouts(rollouts, 4, FitnessAggregation::kCvar, 0.3, EvaluationMode::kFull).f, 0.45);
  EXPECT_DOUBLE_EQ(aggregate_fitness({-0.2, -0.6, -0.1, -0.3}, FitnessAggregation::kCvar, 1.0), -0.3);
  EXPECT_EQ(aggregate_fitness({-0.1, -0.2, -0.3, -0.4, -0.5, -0.6, -0.7, -0.8, -0.9, -1.0}, FitnessAggregation::kQuantile, 0.7),
            -0.4);  // ⌈0.7 · 10⌉ = 7th lowest, not the 8th
}

TEST(RobustAggregation, OneViolatedRolloutMakesTheCandidateInfeasible) {
  const std::vector<RolloutResult> rollouts = {result({-1.0, -1.0}, -0.2), result({-1.0, 0.25}, -0.4, true, "x"),
                                               result({std::nan(""), -2.0}, -0.1, true, "y")};
  using optimize::EvaluationMode;
  const optimize::Evaluation full = aggregate_rollouts(rollouts, 3, FitnessAggregation::kMean, 0.5, EvaluationMode::kFull);
  EXPECT_TRUE(std::isnan(full.g[0]));
  EXPECT_EQ(full.g[1], 0.25);
  EXPECT_FALSE(full.feasible());
  EXPECT_TRUE(full.objective_evaluated);  // full mode: the objective of an infeasible point too
  EXPECT_EQ(full.status, "rollout 1: x");
  const optimize::Evaluation first =
      aggregate_rollouts(rollouts, 3, FitnessAggregation::kMean, 0.5, EvaluationMode::kConstraintsFirst);
  EXPECT_FALSE(first.objective_evaluated);
  EXPECT_TRUE(std::isnan(first.f));
  // Fewer rollouts than K (an early stop): no objective even in full mode.
  const std::vector<RolloutResult> two(rollouts.begin(), rollouts.begin() + 2);
  EXPECT_FALSE(aggregate_rollouts(two, 3, FitnessAggregation::kMean, 0.5, EvaluationMode::kFull).objective_evaluated);
}

TEST(RobustEvaluation, NothingPerturbedEqualsTheNominalProblemBitwise) {
  const ScenarioModel nominal(testing::parse_text(short_rb1("")));
  const ScenarioModel robust(testing::parse_text(short_rb1("{rollouts: 3, fitness: cvar, level: 0.5}")));
  const RolloutProblem a(nominal), b(robust);
  ASSERT_EQ(b.rollouts(), 3);
  for (const auto& x : random_candidates(3, 15)) {
    for (auto mode : {optimize::EvaluationMode::kFull, optimize::EvaluationMode::kConstraintsFirst}) {
      const optimize::Evaluation ea = a.evaluate(x, mode), eb = b.evaluate(x, mode);
      EXPECT_EQ(ea.g, eb.g);
      EXPECT_EQ(ea.objective_evaluated, eb.objective_evaluated);
      if (ea.objective_evaluated) {
        EXPECT_EQ(ea.f, eb.f);
      }
    }
  }
}

TEST(RobustEvaluation, PerturbedEvaluationsAreIdenticalForOneAndTwoThreads) {
  const ScenarioModel model(testing::parse_text(short_rb1(
      "{rollouts: 5, chunk: 2, seed: 4, mass: 0.1, com: 0.01, damping: [0, 0.2], friction: [0, 0.1], q0_deg: 2, "
      "target: 0.02, torque_noise: 0.5, delay: 0.5, obstacles: 0.01}")));
  const RolloutProblem problem(model);
  const BatchEvaluator one(problem, 1), two(problem, 2);
  auto candidates = random_candidates(3, 15);
  candidates.push_back(model.scenario().optimizer.start);
  for (auto mode : {optimize::EvaluationMode::kFull, optimize::EvaluationMode::kConstraintsFirst}) {
    const auto a = one.evaluate(candidates, mode);
    const auto b = two.evaluate(candidates, mode);
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      EXPECT_EQ(a[i].g, b[i].g) << i;
      EXPECT_EQ(a[i].objective_evaluated, b[i].objective_evaluated) << i;
      if (a[i].objective_evaluated) {
        EXPECT_EQ(a[i].f, b[i].f) << i;
      }
      EXPECT_EQ(a[i].status, b[i].status) << i;
    }
    // One candidate alone (the (1+1) case): its rollouts run in parallel.
    const auto single = two.evaluate({candidates.back()}, mode);
    EXPECT_EQ(single[0].g, a.back().g);
  }
  // The perturbed rollouts differ from the nominal one and the worst case is their max.
  const Eigen::VectorXd x = model.scenario().optimizer.start;
  std::vector<RolloutResult> each;
  for (int k = 0; k < problem.rollouts(); ++k) each.push_back(problem.rollout(k, x, {}));
  EXPECT_NE(each[1].fitness, each[0].fitness);
  const optimize::Evaluation e = problem.evaluate(x, optimize::EvaluationMode::kFull);
  for (std::size_t i = 0; i < e.g.size(); ++i) {
    double worst = -std::numeric_limits<double>::infinity();
    for (const auto& r : each) worst = std::max(worst, r.constraints[i]);
    EXPECT_EQ(e.g[i], worst) << i;
  }
  double sum = 0.0;
  for (const auto& r : each) sum += r.fitness;
  EXPECT_EQ(e.f, -(sum / 5.0));
}

}  // namespace
}  // namespace safeprio::engine
