// The SLSQP baseline on the paper's analytic problems from the authors' starts.
#include "safeprio/optimize/analytic_problems.hpp"
#include "safeprio/optimize/feasible_start.hpp"
#include "safeprio/optimize/optimizer.hpp"

#include "optimize/optimizer_test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace safeprio::optimize {
namespace {

/// The paper's protocol with the default seed (SLSQP draws no random numbers).
OptimizerSettings settings_for(const Problem& p, long budget = 5000, nlohmann::json options = nlohmann::json::object()) {
  return testing::settings_for(p, OptimizerSettings{}.seed, budget, std::move(options));
}

class SlsqpOnPaperProblems : public ::testing::TestWithParam<std::string> {};

TEST_P(SlsqpOnPaperProblems, ReachesTheOptimumFromThePublishedStartStrictlyFeasible) {
  const auto p = make_analytic_problem(GetParam());
  for (const int gradient : {0, 1}) {
    auto opt = make_optimizer("slsqp", settings_for(*p, 5000, {{"gradient", gradient}}));
    const OptimizerResult r = run(*opt, *p);
    const double f_star = *p->optimal_value();
    ASSERT_TRUE(r.feasible) << "gradient " << gradient;
    // Recomputed independently of the optimizer's bookkeeping.
    const Evaluation e = p->evaluate(r.x_best, EvaluationMode::kFull);
    EXPECT_TRUE(e.feasible()) << "violation " << e.violation();
    EXPECT_EQ(e.f, r.f_best);
    EXPECT_LE(r.f_best - f_star, 1e-6 * std::max(1.0, std::abs(f_star))) << "gradient " << gradient;
    EXPECT_LT((r.x_best - *p->optimum()).norm(), 1e-3 * p->bounds().width().norm());
    EXPECT_LE(r.evaluations, 5000);
    EXPECT_EQ(r.objective_evaluations, r.evaluations);  // kFull: every point pays both
    EXPECT_EQ(r.constraint_evaluations, r.evaluations);
    ASSERT_FALSE(r.stop_reasons.empty());
    RecordProperty("evaluations_gradient_" + std::to_string(gradient), static_cast<int>(r.evaluations));
  }
}

INSTANTIATE_TEST_SUITE_P(Slsqp, SlsqpOnPaperProblems, ::testing::Values("g07", "g09", "HB"));

TEST(Slsqp, GradientBatchesAreCountedAndStayInTheBox) {
  const auto p = make_analytic_problem("HB");  // x* has three coordinates on the box
  auto opt = make_optimizer("slsqp", settings_for(*p));
  const Bounds box = p->bounds();
  long told = 0;
  bool first = true;
  while (opt->stop().empty()) {
    const auto candidates = opt->ask();
    // Forward differences: a gradient request is the point and its n neighbours.
    if (first) {
      EXPECT_EQ(candidates.size(), 1u + static_cast<std::size_t>(p->dimension()));
    }
    first = false;
    std::vector<Evaluation> evaluations;
    for (const auto& x : candidates) {
      EXPECT_TRUE(box.contains(x)) << x.transpose();
      evaluations.push_back(p->evaluate(x, EvaluationMode::kFull));
    }
    told += static_cast<long>(candidates.size());
    opt->tell(candidates, evaluations);
  }
  EXPECT_EQ(opt->result().evaluations, told);
}

TEST(Slsqp, RespectsTheBudget) {
  const auto p = make_analytic_problem("g07");
  auto opt = make_optimizer("slsqp", settings_for(*p, 30));
  const OptimizerResult r = run(*opt, *p);
  EXPECT_LE(r.evaluations, 30);
  EXPECT_GT(r.evaluations, 30 - 11);  // batches are n + 1 = 11 points
  EXPECT_EQ(r.stop_reasons, std::vector<std::string>{"max_evaluations"});
  EXPECT_TRUE(r.feasible);  // the start itself is feasible and was evaluated
}

// A gradient costs 1 + n evaluations: below that the start alone is
// evaluated, and it is the result; the last unit of a budget goes to the
// newest iterate instead of being left unused.
TEST(Slsqp, BudgetsBelowAGradientEvaluateTheStart) {
  const auto p = make_analytic_problem("g07");
  const long n = p->dimension();
  for (long budget = 1; budget <= n + 2; ++budget) {
    SCOPED_TRACE("budget " + std::to_string(budget));
    const OptimizerSettings settings = settings_for(*p, budget);
    auto opt = make_optimizer("slsqp", settings);
    const OptimizerResult r = run(*opt, *p);
    EXPECT_EQ(r.stop_reasons, std::vector<std::string>{"max_evaluations"});
    ASSERT_EQ(r.x_best.size(), n);
    if (budget < n + 1) {
      EXPECT_EQ(r.evaluations, 1);
      EXPECT_EQ(r.x_best, settings.x0);
      EXPECT_EQ(r.f_best, p->evaluate(settings.x0, EvaluationMode::kFull).f);
    } else {
      EXPECT_EQ(r.evaluations, budget == n + 1 ? n + 1 : n + 2);  // the gradient, then the next iterate alone
    }
  }
  // A run that ended on such a truncated batch resumes from its state exactly.
  auto first = make_optimizer("slsqp", settings_for(*p, n + 2));
  const OptimizerResult ended = run(*first, *p);
  auto resumed = make_optimizer("slsqp", settings_for(*p, n + 2));
  resumed->set_state(nlohmann::json::parse(first->state().dump()));
  EXPECT_EQ(resumed->result().evaluations, ended.evaluations);
  EXPECT_EQ(resumed->result().x_best, ended.x_best);
  EXPECT_EQ(resumed->stop(), ended.stop_reasons);
}

TEST(Slsqp, DeterministicAndStateReplaysExactly) {
  const auto p = make_analytic_problem("g09");
  auto reference = make_optimizer("slsqp", settings_for(*p));
  const OptimizerResult full = run(*reference, *p);

  auto first = make_optimizer("slsqp", settings_for(*p));
  for (int k = 0; k < 5 && first->stop().empty(); ++k) {
    const auto c = first->ask();
    std::vector<Evaluation> e;
    for (const auto& x : c) e.push_back(p->evaluate(x, EvaluationMode::kFull));
    first->tell(c, e);
  }
  const nlohmann::json saved = first->state();
  auto resumed = make_optimizer("slsqp", settings_for(*p));
  resumed->set_state(nlohmann::json::parse(saved.dump()));
  EXPECT_EQ(resumed->result().evaluations, first->result().evaluations);
  const OptimizerResult after = run(*resumed, *p);
  EXPECT_EQ(after.x_best, full.x_best);
  EXPECT_EQ(after.f_best, full.f_best);
  EXPECT_EQ(after.evaluations, full.evaluations);
  EXPECT_EQ(after.stop_reasons, full.stop_reasons);

  auto mismatched = make_optimizer("slsqp", settings_for(*make_analytic_problem("g09"), 5000, {{"gradient", 1}}));
  EXPECT_THROW(mismatched->set_state(saved), std::invalid_argument);
}

TEST(Slsqp, RejectsBadOptions) {
  const auto p = make_analytic_problem("TR2");
  EXPECT_THROW(make_optimizer("slsqp", settings_for(*p, 5000, {{"gradient", 2}})), std::invalid_argument);
  EXPECT_THROW(make_optimizer("slsqp", settings_for(*p, 5000, {{"step", 1.0}})), std::invalid_argument);
  EXPECT_THROW(make_optimizer("slsqp", settings_for(*p, 0)), std::invalid_argument);
}

}  // namespace
}  // namespace safeprio::optimize
