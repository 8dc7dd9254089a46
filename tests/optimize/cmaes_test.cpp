#include "safeprio/optimize/cmaes.hpp"

#include "optimize/optimizer_test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>

namespace safeprio::optimize {
namespace {

using testing::SmoothFunction;

TEST(Cmaes, DefaultConstantsAtN10MatchHansensTutorial) {
  const CmaesParams p = CmaesParams::defaults(10);  // docs/PAPER.md §3.1, four significant digits
  EXPECT_EQ(p.lambda, 10);
  EXPECT_EQ(p.mu, 5);
  EXPECT_NEAR(p.weights.sum(), 1.0, 1e-15);
  for (int i = 1; i < p.mu; ++i) EXPECT_LT(p.weights[i], p.weights[i - 1]);
  EXPECT_NEAR(p.mu_eff, 3.1673, 5e-5);
  EXPECT_NEAR(p.c_sigma, 0.2844, 5e-5);
  EXPECT_NEAR(p.d_sigma, 1.2844, 5e-5);
  EXPECT_NEAR(p.c_c, 0.2950, 5e-5);
  EXPECT_NEAR(p.c_1, 0.01528, 5e-6);
  EXPECT_NEAR(p.c_mu, 0.02015, 5e-6);
  // The approximation √n(1 − 1/(4n) + 1/(21n²)) = 3.08473 of E‖N(0, I₁₀)‖ = √2 Γ(5.5)/Γ(5) = 3.08430.
  EXPECT_NEAR(p.chi_n, 3.08473, 5e-6);
  EXPECT_NEAR(p.chi_n, 3.08430, 5e-4);
  EXPECT_EQ(CmaesParams::defaults(15).lambda, 12);
  EXPECT_EQ(CmaesParams::defaults(25).lambda, 13);
}

OptimizerSettings smooth_settings(const Problem& p, double x0, double step, std::uint64_t seed, long budget) {
  OptimizerSettings s;
  s.bounds = p.bounds();
  s.x0 = Eigen::VectorXd::Constant(p.dimension(), x0);
  s.initial_step = Eigen::VectorXd::Constant(p.dimension(), step);
  s.seed = seed;
  s.max_evaluations = budget;
  s.options = {{"f_target", 1e-8}};
  return s;
}

TEST(Cmaes, ReachesOneEMinusEightOnSphereEllipsoidAndRosenbrockIn10D) {
  struct Case {
    SmoothFunction::Kind kind;
    double x0;
    long max_evaluations;  // published (μ/μ_w, λ)-CMA-ES figures at n = 10, with margin
  };
  // Sphere ≈ 1.3e3, ellipsoid (cond 1e6) ≈ 6e3, Rosenbrock ≈ 6e3 evaluations to 1e-8.
  for (const Case c : {Case{SmoothFunction::Kind::kSphere, 3.0, 2000}, Case{SmoothFunction::Kind::kEllipsoid, 3.0, 9000},
                       Case{SmoothFunction::Kind::kRosenbrock, 0.0, 9000}}) {
    const SmoothFunction f(c.kind, 10);
    auto opt = make_optimizer("cmaes", smooth_settings(f, c.x0, 1.0, 3, 50000));
    const OptimizerResult r = run(*opt, f);
    std::printf("  %-10s f_best %.3g after %ld evaluations\n", f.name().c_str(), r.f_best, r.evaluations);
    EXPECT_LE(r.f_best, 1e-8) << f.name();
    EXPECT_LE(r.evaluations, c.max_evaluations) << f.name();
    EXPECT_EQ(r.stop_reasons, std::vector<std::string>{"f_target"}) << f.name();
  }
}

TEST(Cmaes, RosenbrockEvaluationCountsOverTwentySeeds) {
  const SmoothFunction rosenbrock(SmoothFunction::Kind::kRosenbrock, 10);
  int under_8000 = 0;
  std::vector<double> evaluations;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    auto opt = make_optimizer("cmaes", smooth_settings(rosenbrock, 0.0, 1.0, seed, 20000));
    const OptimizerResult r = run(*opt, rosenbrock);
    if (r.f_best <= 1e-8) {
      evaluations.push_back(static_cast<double>(r.evaluations));
      under_8000 += r.evaluations < 8000 ? 1 : 0;
    }
  }
  std::printf("  10-D Rosenbrock to 1e-8: %d/20 under 8000 evaluations, median %.0f over %zu successes\n", under_8000,
              testing::median(evaluations), evaluations.size());
  EXPECT_GE(under_8000, 16) << "most seeds (the rest may visit the local minimum near x₁ = −1)";
}

/// f = Σ (x_i − 7)² on [−5, 5]^n: the optimum (5, ..., 5) is a corner of the box.
class CornerSphere final : public Problem {
 public:
  std::string name() const override { return "corner-sphere"; }
  int dimension() const override { return 5; }
  int constraint_count() const override { return 0; }
  Bounds bounds() const override { return {Eigen::VectorXd::Constant(5, -5.0), Eigen::VectorXd::Constant(5, 5.0)}; }
  Evaluation evaluate(const Eigen::VectorXd& x, EvaluationMode) const override {
    Evaluation e;
    e.f = (x.array() - 7.0).square().sum();
    return e;
  }
  std::optional<double> optimal_value() const override { return 20.0; }
};

TEST(Cmaes, CandidatesStayInTheBoxAndReachAnOptimumOnItsCorner) {
  const CornerSphere f;
  testing::AuditedProblem audited(f);
  OptimizerSettings s = smooth_settings(f, 0.0, 1.0, 4, 10000);
  s.options = nlohmann::json::object();
  auto opt = make_optimizer("cmaes", s);
  const OptimizerResult r = run(*opt, audited);
  EXPECT_FALSE(audited.any_outside_box());
  EXPECT_NEAR(r.f_best, 20.0, 1e-6);
  EXPECT_TRUE(f.bounds().contains(opt->mean()));
}

TEST(Cmaes, SameSeedSameRunBitwise) {
  const SmoothFunction f(SmoothFunction::Kind::kEllipsoid, 8);
  auto a = make_optimizer("cmaes", smooth_settings(f, 2.0, 1.0, 17, 3000));
  auto b = make_optimizer("cmaes", smooth_settings(f, 2.0, 1.0, 17, 3000));
  auto c = make_optimizer("cmaes", smooth_settings(f, 2.0, 1.0, 18, 3000));
  const OptimizerResult ra = run(*a, f), rb = run(*b, f), rc = run(*c, f);
  EXPECT_EQ(ra.x_best, rb.x_best);
  EXPECT_EQ(std::memcmp(&ra.f_best, &rb.f_best, sizeof(double)), 0);
  EXPECT_EQ(a->state().dump(), b->state().dump());
  EXPECT_NE(ra.x_best, rc.x_best);
}

TEST(Cmaes, CheckpointedRunEqualsUninterruptedRunBitwise) {
  for (const std::string algo : {"cmaes", "cmaes-vanilla", "cmaes-adaptive"}) {
    const auto g09 = make_analytic_problem("g09");
    const OptimizerSettings s = testing::settings_for(*g09, 5, 3000);
    auto whole = make_optimizer(algo, s);
    const OptimizerResult r_whole = run(*whole, *g09);

    auto first = make_optimizer(algo, s);
    for (int generation = 0; generation < 37; ++generation) {  // crosses several lazy eigendecompositions
      const auto xs = first->ask();
      std::vector<Evaluation> es;
      for (const auto& x : xs) es.push_back(g09->evaluate(x, first->evaluation_mode()));
      first->tell(xs, es);
    }
    first->ask();  // checkpoint with a generation pending
    const std::string checkpoint = first->state().dump();
    auto resumed = make_optimizer(algo, s);
    resumed->set_state(nlohmann::json::parse(checkpoint));
    const OptimizerResult r_resumed = run(*resumed, *g09);
    EXPECT_EQ(r_resumed.x_best, r_whole.x_best) << algo;
    EXPECT_EQ(std::memcmp(&r_resumed.f_best, &r_whole.f_best, sizeof(double)), 0) << algo;
    EXPECT_EQ(r_resumed.evaluations, r_whole.evaluations) << algo;
    EXPECT_EQ(resumed->state().dump(), whole->state().dump()) << algo;
  }
}

TEST(Cmaes, StopsOnTolFunWhenConverged) {
  const SmoothFunction f(SmoothFunction::Kind::kSphere, 4);
  OptimizerSettings s = smooth_settings(f, 1.0, 1.0, 2, 100000);
  s.options = nlohmann::json::object();
  auto opt = make_optimizer("cmaes", s);
  const OptimizerResult r = run(*opt, f);
  EXPECT_LT(r.evaluations, 100000);
  EXPECT_LT(r.f_best, 1e-12);
  bool converged = false;
  for (const auto& reason : r.stop_reasons) converged = converged || reason == "tol_fun" || reason == "tol_x";
  EXPECT_TRUE(converged);
}

TEST(Cmaes, RejectsUnknownOptions) {
  const SmoothFunction f(SmoothFunction::Kind::kSphere, 4);
  OptimizerSettings s = smooth_settings(f, 1.0, 1.0, 2, 1000);
  s.options = {{"epsilon", 0.1}};  // an adaptive-penalty key is not a cmaes key
  EXPECT_THROW(make_optimizer("cmaes", s), std::invalid_argument);
  EXPECT_NO_THROW(make_optimizer("cmaes-adaptive", s));
  s.options = {{"lambda", 1}};
  EXPECT_THROW(make_optimizer("cmaes", s), std::invalid_argument);
}

// Below one generation the method would evaluate nothing and return no best
// point (the bug: `optimize rb1 --algo cmaes --budget 6` then failed in the
// priority profile with "expected 15 parameters, got 0"). The budget is
// refused at construction naming the minimum; exactly λ evaluates one
// generation and returns a best point of the problem's dimension.
TEST(Cmaes, RefusesABudgetBelowOneGenerationAndRunsOneAtLambda) {
  const SmoothFunction f(SmoothFunction::Kind::kSphere, 15);  // λ = 12, as on RB1/RB2
  for (const char* algo : {"cmaes", "cmaes-vanilla", "cmaes-adaptive"}) {
    for (long budget : {1L, 6L, 11L}) {
      try {
        make_optimizer(algo, smooth_settings(f, 1.0, 0.5, 1, budget));
        ADD_FAILURE() << algo << " accepted a budget of " << budget;
      } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::strstr(e.what(), "at least 12"), nullptr) << e.what();
        EXPECT_NE(std::strstr(e.what(), algo), nullptr) << e.what();
      }
    }
    auto opt = make_optimizer(algo, smooth_settings(f, 1.0, 0.5, 1, 12));
    const OptimizerResult r = run(*opt, f);
    EXPECT_EQ(r.evaluations, 12) << algo;
    ASSERT_EQ(r.x_best.size(), 15) << algo;
    EXPECT_TRUE(std::isfinite(r.f_best)) << algo;
    EXPECT_DOUBLE_EQ(r.f_best, f.evaluate(r.x_best, EvaluationMode::kFull).f) << algo;
    // A smaller λ lowers the minimum accordingly.
    OptimizerSettings s = smooth_settings(f, 1.0, 0.5, 1, 6);
    s.options = {{"lambda", 6}};
    EXPECT_NO_THROW(make_optimizer(algo, s)) << algo;
  }
}

}  // namespace
}  // namespace safeprio::optimize
