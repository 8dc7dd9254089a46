#include "safeprio/optimize/cmaes11_constrained.hpp"

#include "optimize/optimizer_test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>

namespace safeprio::optimize {
namespace {

using testing::SmoothFunction;

TEST(Cmaes11Constrained, DefaultConstantsAtN10) {
  // docs/PAPER.md §3.4 evaluated by hand at n = 10.
  const Cmaes11Params p = Cmaes11Params::defaults(10);
  EXPECT_DOUBLE_EQ(p.d, 6.0);
  EXPECT_DOUBLE_EQ(p.c, 1.0 / 6.0);
  EXPECT_DOUBLE_EQ(p.c_p, 1.0 / 12.0);
  EXPECT_DOUBLE_EQ(p.p_target, 2.0 / 11.0);
  EXPECT_DOUBLE_EQ(p.c_plus, 2.0 / 106.0);
  EXPECT_NEAR(p.c_minus, 0.4 / 40.810717055, 1e-10);  // 10^1.6 = 39.810717055
  EXPECT_DOUBLE_EQ(p.c_c, 1.0 / 12.0);
  EXPECT_DOUBLE_EQ(p.beta, 0.1 / 12.0);
}

TEST(Cmaes11Constrained, FirstCandidateIsTheStart) {
  const auto g07 = make_analytic_problem("g07");
  auto opt = make_optimizer("cmaes11-constrained", testing::settings_for(*g07, 3, 1000));
  EXPECT_EQ(opt->evaluation_mode(), EvaluationMode::kConstraintsFirst);
  const auto first = opt->ask();
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(first[0], *g07->published_start());
  EXPECT_EQ(opt->ask()[0], first[0]) << "ask() before tell() returns the pending candidate again";
}

TEST(Cmaes11Constrained, RejectsAnInfeasibleStartNamingTheConstraints) {
  const auto g07 = make_analytic_problem("g07");
  OptimizerSettings s = testing::settings_for(*g07, 1, 1000);
  s.x0 = Eigen::VectorXd::Constant(10, 9.0);  // g1 = -105 + 36 + 45 - 27 + 81 = 30 > 0
  auto opt = make_optimizer("cmaes11-constrained", s);
  try {
    run(*opt, *g07);
    FAIL() << "an infeasible start must be rejected";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::strstr(e.what(), "infeasible start"), nullptr) << e.what();
    EXPECT_NE(std::strstr(e.what(), "j=0"), nullptr) << e.what();
  }
}

TEST(Cmaes11Constrained, RejectsBadSettingsAndOptions) {
  const auto g09 = make_analytic_problem("g09");
  OptimizerSettings s = testing::settings_for(*g09, 1, 1000);
  s.max_evaluations = 0;
  EXPECT_THROW(make_optimizer("cmaes11-constrained", s), std::invalid_argument);
  s = testing::settings_for(*g09, 1, 1000, {{"no_such_option", 1.0}});
  EXPECT_THROW(make_optimizer("cmaes11-constrained", s), std::invalid_argument);
  s = testing::settings_for(*g09, 1, 1000, {{"beta", 1.5}});
  EXPECT_THROW(make_optimizer("cmaes11-constrained", s), std::invalid_argument);
  s = testing::settings_for(*g09, 1, 1000);
  s.x0[0] = 11.0;  // outside [-10, 10]
  EXPECT_THROW(make_optimizer("cmaes11-constrained", s), std::invalid_argument);
}

TEST(Cmaes11Constrained, ConvergesOnTheSphereWithTheMaintainedInverseExact) {
  const SmoothFunction sphere(SmoothFunction::Kind::kSphere, 10);
  OptimizerSettings s;
  s.bounds = sphere.bounds();
  s.x0 = Eigen::VectorXd::Constant(10, 2.0);
  s.initial_step = Eigen::VectorXd::Constant(10, 1.0);
  s.max_evaluations = 20000;
  s.seed = 5;
  auto opt = make_optimizer("cmaes11-constrained", s);
  const OptimizerResult r = run(*opt, sphere);
  EXPECT_LT(r.f_best, 1e-12);
  EXPECT_LT(r.evaluations, 6000) << "the (1+1)-CMA-ES needs about 10·n·log(f0/f) samples on the sphere";
  EXPECT_EQ(r.objective_evaluations, r.evaluations);
  EXPECT_EQ(r.constraint_evaluations, 0);
  // A⁻¹ was never recomputed: only rank-one updates. It must still invert A.
  double residual = 1.0;
  for (const auto& [key, value] : opt->diagnostics()) {
    if (key == "inverse_residual") residual = value;
  }
  EXPECT_LT(residual, 1e-9);
}

TEST(Cmaes11Constrained, InfeasibleCandidatesCostNoObjectiveAndLeaveTheParentAlone) {
  const auto g07 = make_analytic_problem("g07");
  auto opt = make_optimizer("cmaes11-constrained", testing::settings_for(*g07, 11, 3000));
  long feasible = 0, infeasible = 0;
  while (opt->stop().empty()) {
    const auto x = opt->ask();
    const Eigen::VectorXd parent_before = opt->mean();
    const Evaluation e = g07->evaluate(x[0], opt->evaluation_mode());
    opt->tell(x, {e});
    if (e.feasible()) {
      ++feasible;
    } else {
      ++infeasible;
      EXPECT_EQ(opt->mean(), parent_before) << "an infeasible sample never replaces the parent";
    }
  }
  const OptimizerResult r = opt->result();
  EXPECT_GT(infeasible, 100) << "g07's optimum lies on six constraints: many samples violate";
  EXPECT_EQ(r.objective_evaluations, feasible);
  EXPECT_EQ(r.constraint_evaluations, feasible + infeasible);
  EXPECT_EQ(r.evaluations, feasible + infeasible);
  double residual = 1.0;
  for (const auto& [key, value] : opt->diagnostics()) {
    if (key == "inverse_residual") residual = value;
  }
  EXPECT_LT(residual, 1e-8) << "A⁻¹ kept by Sherman–Morrison must still invert A";
}

TEST(Cmaes11Constrained, BoxIsNeverLeftAndBoxOptimaAreReached) {
  // HB's optimum has three coordinates on the box: the box is handled as constraints.
  const testing::Study st = testing::study("cmaes11-constrained", "HB", 5, 20000, 1e-6, 20000, true);
  EXPECT_EQ(st.outside_box_runs, 0);
  EXPECT_EQ(st.parent_infeasible_runs, 0);
  EXPECT_EQ(st.successes, 5);
}

TEST(Cmaes11Constrained, SameSeedSameRunBitwiseAndSeedsMatter) {
  const auto g09 = make_analytic_problem("g09");
  auto a = make_optimizer("cmaes11-constrained", testing::settings_for(*g09, 21, 2000));
  auto b = make_optimizer("cmaes11-constrained", testing::settings_for(*g09, 21, 2000));
  auto c = make_optimizer("cmaes11-constrained", testing::settings_for(*g09, 22, 2000));
  const OptimizerResult ra = run(*a, *g09), rb = run(*b, *g09), rc = run(*c, *g09);
  EXPECT_EQ(std::memcmp(&ra.f_best, &rb.f_best, sizeof(double)), 0);
  EXPECT_EQ(ra.x_best, rb.x_best);
  EXPECT_EQ(a->state().dump(), b->state().dump());
  EXPECT_NE(ra.x_best, rc.x_best);
}

TEST(Cmaes11Constrained, CheckpointedRunEqualsUninterruptedRunBitwise) {
  const auto g07 = make_analytic_problem("g07");
  const OptimizerSettings s = testing::settings_for(*g07, 8, 2500);
  auto whole = make_optimizer("cmaes11-constrained", s);
  const OptimizerResult r_whole = run(*whole, *g07);

  auto first = make_optimizer("cmaes11-constrained", s);
  for (int i = 0; i < 700; ++i) {
    const auto x = first->ask();
    first->tell(x, {g07->evaluate(x[0], EvaluationMode::kConstraintsFirst)});
  }
  first->ask();  // a checkpoint may also be taken between ask() and tell()
  const std::string checkpoint = first->state().dump();
  auto resumed = make_optimizer("cmaes11-constrained", s);
  resumed->set_state(nlohmann::json::parse(checkpoint));
  const OptimizerResult r_resumed = run(*resumed, *g07);

  EXPECT_EQ(r_resumed.x_best, r_whole.x_best);
  EXPECT_EQ(std::memcmp(&r_resumed.f_best, &r_whole.f_best, sizeof(double)), 0);
  EXPECT_EQ(r_resumed.evaluations, r_whole.evaluations);
  EXPECT_EQ(r_resumed.objective_evaluations, r_whole.objective_evaluations);
  EXPECT_EQ(resumed->state().dump(), whole->state().dump());
}

TEST(Cmaes11Constrained, SetStateRejectsAForeignState) {
  const auto g07 = make_analytic_problem("g07");
  const auto g09 = make_analytic_problem("g09");
  auto a = make_optimizer("cmaes11-constrained", testing::settings_for(*g07, 1, 100));
  auto b = make_optimizer("cmaes11-constrained", testing::settings_for(*g09, 1, 100));
  EXPECT_THROW(b->set_state(a->state()), std::invalid_argument);
  EXPECT_THROW(b->set_state(nlohmann::json::object()), std::invalid_argument);
}

// The acceptance study on a seed subset (the full 40 seeds × 8
// problems run in cmaes11_constrained_slowtest.cpp): success within 20000
// objective evaluations, parent feasible at every iteration, never outside the box.
TEST(Cmaes11Constrained, SolvesTheAnalyticSuiteFromTheFeasibleStart) {
  for (const std::string& name : analytic_problem_names()) {
    const testing::Study st = testing::study("cmaes11-constrained", name, 8, 40000, 1e-6, 20000, true);
    std::printf("  %-5s successes %d/%d  median objective evaluations %.0f\n", name.c_str(), st.successes, st.runs,
                st.median_objective_evaluations);
    EXPECT_GE(st.successes, 7) << name;
    EXPECT_EQ(st.parent_infeasible_runs, 0) << name;
    EXPECT_EQ(st.outside_box_runs, 0) << name;
  }
}

}  // namespace
}  // namespace safeprio::optimize
