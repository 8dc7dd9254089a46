#include "safeprio/optimize/cmaes11_restarts.hpp"

#include "optimize/optimizer_test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdint>
#include <string>

namespace safeprio::optimize {
namespace {

constexpr const char* kAlgo = "cmaes11-restarts";

double restarts_of(const Optimizer& opt) {
  double restarts = 0;
  for (const auto& [k, v] : opt.diagnostics())
    if (k == "restarts") restarts = v;
  return restarts;
}

/// A testing::traced_run that also records the most restarts seen.
struct Trace : testing::Trace {
  long max_restarts = 0;
};

Trace trace(const std::string& algo, const Problem& problem, const OptimizerSettings& s) {
  Trace t;
  static_cast<testing::Trace&>(t) = testing::traced_run(algo, problem, s, [&t](const Optimizer& opt) {
    t.max_restarts = std::max(t.max_restarts, static_cast<long>(restarts_of(opt)));
  });
  return t;
}

TEST(Cmaes11Restarts, IsRegisteredAndNeedsConstraintsFirst) {
  EXPECT_EQ(testing::family_interface_mismatches(kAlgo), "");
}

TEST(Cmaes11Restarts, RejectsAnInfeasibleStartAndBadOptions) {
  EXPECT_FALSE(testing::infeasible_start_accepted(kAlgo));
  const auto g07 = make_analytic_problem("g07");
  using nlohmann::json;
  EXPECT_EQ(testing::bad_options_accepted(kAlgo, *g07,
                                          {json{{"patience", 0}}, json{{"patience", 2.5}},
                                           json{{"small_sigma_factor", 1.0}}, json{{"sigma0", -1.0}},
                                           json{{"beta", 2.0}}, json{{"no_such_key", 1.0}}}),
            "");
  // Inner (1+1) options pass through; a patience given as a double with an integer value is fine.
  EXPECT_NO_THROW(make_optimizer(kAlgo, testing::settings_for(*g07, 1, 1000, {{"beta", 0.01}, {"patience", 300.0}})));
}

TEST(Cmaes11Restarts, RestartScheduleAlternatesBipopRegimes) {
  Cmaes11RestartParams p = Cmaes11RestartParams::defaults(10);
  p.sigma0 = 2.0;
  p.small_sigma_factor = 0.5;
  EXPECT_DOUBLE_EQ(p.restart_sigma(0), 2.0);
  EXPECT_DOUBLE_EQ(p.restart_sigma(1), 1.0);
  EXPECT_DOUBLE_EQ(p.restart_sigma(2), 2.0);
  EXPECT_DOUBLE_EQ(p.restart_sigma(3), 0.5);
  EXPECT_DOUBLE_EQ(p.restart_sigma(5), 0.25);
  p.patience = 35;
  EXPECT_EQ(Cmaes11RestartParams::patience_for(2.0 / 11.0), 35);  // (9/11)^34 > 1e-3 > (9/11)^35
  EXPECT_EQ(p.local_patience(0), 35);
  EXPECT_EQ(p.local_patience(3), 280);
}

TEST(Cmaes11Restarts, EqualsThePlainOnePlusOneUntilItsFirstRestart) {
  // With a patience longer than the budget and no inner stop, no restart
  // happens: the method must then be the (1+1), point for point.
  const auto g09 = make_analytic_problem("g09");
  const Trace plain = trace("cmaes11-constrained", *g09, testing::settings_for(*g09, 5, 1500));
  const Trace wrapped = trace(kAlgo, *g09, testing::settings_for(*g09, 5, 1500, {{"patience", 100000}}));
  EXPECT_EQ(wrapped.max_restarts, 0);
  ASSERT_EQ(plain.asked.size(), wrapped.asked.size());
  for (std::size_t i = 0; i < plain.asked.size(); ++i) ASSERT_EQ(plain.asked[i], wrapped.asked[i]) << i;
  EXPECT_EQ(plain.result.x_best, wrapped.result.x_best);
}

TEST(Cmaes11Restarts, ARunThatKeepsImprovingIsNotRestarted) {
  // On the sphere the (1+1) succeeds with probability about 2/11 per sample:
  // 100 failures in a row (probability ~1e-9) do not happen, so with a
  // patience of 100 (and every strict improvement counting, tol_fun 0) the
  // first local run must last the whole budget.
  const testing::SmoothFunction sphere(testing::SmoothFunction::Kind::kSphere, 5);
  OptimizerSettings s;
  s.bounds = sphere.bounds();
  s.x0 = Eigen::VectorXd::Constant(5, 3.0);
  s.initial_step = 0.1 * s.bounds.width();
  s.seed = 4;
  s.max_evaluations = 600;
  s.options = {{"patience", 100}, {"tol_fun", 0.0}};
  const Trace t = trace(kAlgo, sphere, s);
  EXPECT_EQ(t.max_restarts, 0);
  EXPECT_LT(t.result.f_best, 1e-6);
}

TEST(Cmaes11Restarts, RestartsNeverReturnAnInfeasibleBestNorExceedTheBudget) {
  // A short patience forces many restarts on problems whose optimum lies on
  // constraints: the best is feasible after every tell, every point lies in the
  // box, and the budget is exact (restart starts cost no evaluation).
  for (const std::string name : {"g06", "g07", "g10", "HB"}) {
    const auto problem = make_analytic_problem(name);
    const OptimizerSettings s = testing::settings_for(*problem, 3, 3000, {{"patience", 2}});
    testing::AuditedProblem audited(*problem);
    const Trace t = trace(kAlgo, audited, s);
    EXPECT_GE(t.max_restarts, 3) << name;
    EXPECT_TRUE(t.best_always_feasible) << name;
    EXPECT_FALSE(audited.any_outside_box()) << name;
    EXPECT_EQ(t.result.evaluations, 3000) << name;
    EXPECT_EQ(static_cast<long>(t.asked.size()), 3000) << name;
  }
}

TEST(Cmaes11Restarts, SameSeedSameRunBitwiseAndSeedsMatter) {
  const auto g07 = make_analytic_problem("g07");
  const nlohmann::json options = {{"patience", 2}};  // restarts happen
  const Trace a = trace(kAlgo, *g07, testing::settings_for(*g07, 21, 2000, options));
  const Trace b = trace(kAlgo, *g07, testing::settings_for(*g07, 21, 2000, options));
  const Trace c = trace(kAlgo, *g07, testing::settings_for(*g07, 22, 2000, options));
  EXPECT_GE(a.max_restarts, 1);
  EXPECT_EQ(testing::result_bits(a.result), testing::result_bits(b.result));
  EXPECT_EQ(a.asked, b.asked);
  EXPECT_NE(a.result.x_best, c.result.x_best);
}

TEST(Cmaes11Restarts, CheckpointedRunEqualsUninterruptedRunBitwise) {
  // Checkpoints taken inside a local run after several restarts, once between
  // tell() and ask() and once between ask() and tell().
  const auto g10 = make_analytic_problem("g10");
  const OptimizerSettings s = testing::settings_for(*g10, 8, 2500, {{"patience", 2}});
  EXPECT_EQ(testing::checkpoint_mismatches(kAlgo, *g10, s, {900},
                                           [](const Optimizer& first, int) { EXPECT_GE(restarts_of(first), 1.0); }),
            "");
}

TEST(Cmaes11Restarts, SetStateRejectsAForeignState) {
  EXPECT_EQ(testing::foreign_state_accepted(kAlgo, "cmaes11-constrained"), "");
  const auto g07 = make_analytic_problem("g07");
  auto a = make_optimizer(kAlgo, testing::settings_for(*g07, 1, 100));
  nlohmann::json broken = a->state();
  broken.erase("inner");
  EXPECT_THROW(a->set_state(broken), std::invalid_argument);
}

// Reaches the known optima of the analytic suite from the feasible start,
// parent feasible at every iteration, never outside the box (8 seeds; the
// same criterion as the (1+1)'s acceptance study).
TEST(Cmaes11Restarts, SolvesTheAnalyticSuiteFromTheFeasibleStart) {
  EXPECT_EQ(testing::analytic_suite_shortfalls(kAlgo), "");
}

}  // namespace
}  // namespace safeprio::optimize
