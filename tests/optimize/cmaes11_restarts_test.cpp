#include "safeprio/optimize/cmaes11_restarts.hpp"

#include "optimize/optimizer_test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstring>
#include <string>

namespace safeprio::optimize {
namespace {

constexpr const char* kAlgo = "cmaes11-restarts";

/// Runs to the end, recording every told evaluation and the best after each tell.
struct Trace {
  OptimizerResult result;
  std::vector<Eigen::VectorXd> asked;
  bool best_always_feasible = true;
  long max_restarts = 0;
};

Trace trace(const std::string& algo, const Problem& problem, const OptimizerSettings& s) {
  auto opt = make_optimizer(algo, s);
  Trace t;
  while (opt->stop().empty()) {
    const auto x = opt->ask();
    t.asked.push_back(x[0]);
    opt->tell(x, {problem.evaluate(x[0], opt->evaluation_mode())});
    const OptimizerResult r = opt->result();
    // Judged on the problem itself, not on the optimizer's own flag.
    if (!r.feasible || !problem.evaluate(r.x_best, EvaluationMode::kFull).feasible()) t.best_always_feasible = false;
    for (const auto& [k, v] : opt->diagnostics())
      if (k == "restarts") t.max_restarts = std::max(t.max_restarts, static_cast<long>(v));
  }
  t.result = opt->result();
  return t;
}

TEST(Cmaes11Restarts, IsRegisteredAndNeedsConstraintsFirst) {
  const auto g09 = make_analytic_problem("g09");
  auto opt = make_optimizer(kAlgo, testing::settings_for(*g09, 1, 100));
  EXPECT_EQ(opt->name(), kAlgo);
  EXPECT_EQ(opt->evaluation_mode(), EvaluationMode::kConstraintsFirst);
  EXPECT_EQ(opt->ask()[0], testing::settings_for(*g09, 1, 100).x0);
}

TEST(Cmaes11Restarts, RejectsAnInfeasibleStartAndBadOptions) {
  const auto g07 = make_analytic_problem("g07");
  OptimizerSettings s = testing::settings_for(*g07, 1, 1000);
  s.x0 = Eigen::VectorXd::Constant(10, 10.0);  // violates g07's constraints
  auto opt = make_optimizer(kAlgo, s);
  EXPECT_THROW(run(*opt, *g07), std::invalid_argument);
  for (const nlohmann::json& bad : {nlohmann::json{{"patience", 0}}, nlohmann::json{{"patience", 2.5}},
                                    nlohmann::json{{"small_sigma_factor", 1.0}}, nlohmann::json{{"sigma0", -1.0}},
                                    nlohmann::json{{"beta", 2.0}}, nlohmann::json{{"no_such_key", 1.0}}}) {
    try {
      make_optimizer(kAlgo, testing::settings_for(*g07, 1, 1000, bad));
      ADD_FAILURE() << "accepted " << bad.dump();
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::strstr(e.what(), kAlgo), nullptr) << e.what();
    }
  }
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
  auto whole = make_optimizer(kAlgo, s);
  const OptimizerResult r_whole = run(*whole, *g10);
  for (const bool mid_ask : {false, true}) {
    auto first = make_optimizer(kAlgo, s);
    for (int i = 0; i < 900; ++i) {
      const auto x = first->ask();
      first->tell(x, {g10->evaluate(x[0], EvaluationMode::kConstraintsFirst)});
    }
    double restarts = 0;
    for (const auto& [k, v] : first->diagnostics())
      if (k == "restarts") restarts = v;
    EXPECT_GE(restarts, 1.0);
    if (mid_ask) first->ask();
    const std::string checkpoint = first->state().dump();
    auto resumed = make_optimizer(kAlgo, s);
    resumed->set_state(nlohmann::json::parse(checkpoint));
    EXPECT_EQ(resumed->state().dump(), checkpoint);
    EXPECT_EQ(testing::result_bits(run(*resumed, *g10)), testing::result_bits(r_whole));
    EXPECT_EQ(resumed->state().dump(), whole->state().dump());
  }
}

TEST(Cmaes11Restarts, SetStateRejectsAForeignState) {
  const auto g07 = make_analytic_problem("g07");
  const auto g09 = make_analytic_problem("g09");
  auto a = make_optimizer(kAlgo, testing::settings_for(*g07, 1, 100));
  auto b = make_optimizer(kAlgo, testing::settings_for(*g09, 1, 100));
  auto c = make_optimizer("cmaes11-constrained", testing::settings_for(*g07, 1, 100));
  EXPECT_THROW(b->set_state(a->state()), std::invalid_argument);
  EXPECT_THROW(a->set_state(c->state()), std::invalid_argument);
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
