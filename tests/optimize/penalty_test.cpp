// The constraint policies of the CMA-ES variants, by hand, and the penalized
// variants on constrained problems.
#include "safeprio/optimize/cmaes.hpp"

#include "optimize/optimizer_test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

namespace safeprio::optimize {
namespace {

OptimizerSettings two_constraint_settings(nlohmann::json options = nlohmann::json::object()) {
  OptimizerSettings s;
  s.bounds = {Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, 1)};
  s.x0 = Eigen::Vector2d(0, 0);
  s.initial_step = Eigen::Vector2d(0.2, 0.2);
  s.constraint_count = 2;
  s.options = std::move(options);
  return s;
}

Evaluation eval(double f, std::vector<double> g) {
  Evaluation e;
  e.f = f;
  e.g = std::move(g);
  return e;
}

TEST(VanillaPenalty, AddsSquaredViolationAndTheAuthorsOffset) {
  auto policy = make_vanilla_penalty(two_constraint_settings());
  std::vector<double> values;
  policy->rank_values({eval(1.0, {-1.0, -0.5}), eval(1.0, {0.5, -2.0}), eval(2.0, {3.0, 0.25})}, values);
  ASSERT_EQ(values.size(), 3u);
  EXPECT_DOUBLE_EQ(values[0], 1.0);                              // feasible: f itself
  EXPECT_DOUBLE_EQ(values[1], 1.0 + 0.25 + 200.0);               // offset 100 per constraint, r = 1
  EXPECT_DOUBLE_EQ(values[2], 2.0 + 9.0 + 0.0625 + 200.0);
  auto weighted = make_vanilla_penalty(two_constraint_settings({{"penalty_weight", 10.0}, {"violation_offset", 0.0}}));
  weighted->rank_values({eval(1.0, {0.5, -2.0})}, values);
  EXPECT_DOUBLE_EQ(values[0], 1.0 + 2.5);
  EXPECT_THROW(make_vanilla_penalty(two_constraint_settings({{"penalty_weight", -1.0}})), std::invalid_argument);
}

TEST(AdaptivePenalty, WeightsFollowCollangesRuleByHand) {
  // n = 2, λ = 4, ε = 0.5, w₀ = 10. Generation 1: constraint 0 feasible for
  // 3 of 4 samples, constraint 1 for all. D = 1 (only constraint 0 has r̄ < 1),
  // p_target = (1/(λ n))^(1/D) = 1/8.
  auto policy = make_adaptive_penalty(two_constraint_settings({{"epsilon", 0.5}, {"initial_weight", 10.0}}), 4);
  std::vector<double> values;
  const std::vector<Evaluation> generation = {eval(0.0, {-1.0, -1.0}), eval(0.0, {-0.25, -0.75}),
                                              eval(1.0, {0.5, -1.0}), eval(0.0, {-2.0, -3.0})};
  policy->rank_values(generation, values);
  const double w0 = 10.0 * std::exp(0.125 - 0.75);
  const double w1 = 10.0 * std::exp(0.125 - 1.0);
  // γ = (g + ε)/ε; only positive parts count, squared.
  EXPECT_DOUBLE_EQ(values[0], 0.0);                                          // γ = (−1, −1)
  EXPECT_DOUBLE_EQ(values[1], w0 * 0.25 + w1 * 0.0);                         // γ = (0.5, −0.5)
  EXPECT_DOUBLE_EQ(values[2], 1.0 + w0 * 4.0);                               // γ = (2, −1)
  EXPECT_DOUBLE_EQ(values[3], 0.0);
  // Generation 2, everything feasible: r̄₀ = (0.75 + 1)/2 < 1 still, so D = 1 again.
  policy->rank_values({eval(0.0, {-0.25, -1.0}), eval(0.0, {-0.25, -1.0}), eval(0.0, {-0.25, -1.0}),
                       eval(0.0, {-0.25, -1.0})},
                      values);
  EXPECT_DOUBLE_EQ(values[0], w0 * std::exp(0.125 - 1.0) * 0.25);
}

TEST(AdaptivePenalty, WithEveryConstraintSatisfiedLongEnoughTheTargetIsZero) {
  auto policy = make_adaptive_penalty(two_constraint_settings({{"epsilon", 1.0}, {"initial_weight", 1.0}}), 2);
  std::vector<double> values;
  const std::vector<Evaluation> feasible = {eval(0.0, {-0.5, -0.5}), eval(0.0, {-0.5, -0.5})};
  for (int generation = 0; generation < 3; ++generation) policy->rank_values(feasible, values);
  // D = 0 from the first generation on: w ← w·e^(0 − 1) each time; γ = 0.5.
  EXPECT_DOUBLE_EQ(values[0], 2.0 * std::exp(-3.0) * 0.25);
}

TEST(PenaltyVariants, ConvergeOnTr2AndStayInTheBox) {
  // Vanilla: the penalized optimum is the true one (the penalty vanishes on
  // the feasible side). Adaptive: γ⁺ penalizes an ε-band inside the
  // boundary, so the method approaches (1, 1) only as its weights decay.
  for (const auto& [algo, tol] : {std::pair<std::string, double>{"cmaes-vanilla", 1e-6}, {"cmaes-adaptive", 1e-4}}) {
    const testing::Study st = testing::study(algo, "TR2", 10, 5000, tol, 5000, false);
    EXPECT_GE(st.successes, 9) << algo;
    EXPECT_EQ(st.outside_box_runs, 0) << algo;
  }
}

TEST(PenaltyVariants, RespectTheBoxOnHimmelblau) {
  for (const std::string algo : {"cmaes-vanilla", "cmaes-adaptive"}) {
    const testing::Study st = testing::study(algo, "HB", 3, 5000, 1e-6, 5000, false);
    EXPECT_EQ(st.outside_box_runs, 0) << algo;
  }
}

}  // namespace
}  // namespace safeprio::optimize
