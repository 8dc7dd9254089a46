#include "safeprio/optimize/cmaes11_calibrated.hpp"

#include "optimize/optimizer_test_support.hpp"
#include "safeprio/optimize/random.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

namespace safeprio::optimize {
namespace {

constexpr const char* kAlgo = "cmaes11-calibrated";

/// Feasible inside the ball of radius r around c: g = ‖x − c‖ − r; f = Σ x_i.
class BallProblem final : public Problem {
 public:
  BallProblem(Eigen::VectorXd c, double r) : c_(std::move(c)), r_(r) {}
  std::string name() const override { return "ball"; }
  int dimension() const override { return static_cast<int>(c_.size()); }
  int constraint_count() const override { return 1; }
  Bounds bounds() const override {
    return {Eigen::VectorXd::Constant(c_.size(), -10.0), Eigen::VectorXd::Constant(c_.size(), 10.0)};
  }
  Evaluation evaluate(const Eigen::VectorXd& x, EvaluationMode mode) const override {
    Evaluation e;
    e.g = {(x - c_).norm() - r_};
    if (mode == EvaluationMode::kFull || e.g[0] <= 0.0) {
      e.f = x.sum();
      e.objective_evaluated = true;
    } else {
      e.objective_evaluated = false;
    }
    return e;
  }

 private:
  Eigen::VectorXd c_;
  double r_;
};

OptimizerSettings ball_settings(const BallProblem& p, std::uint64_t seed, long budget,
                                nlohmann::json options = nlohmann::json::object()) {
  OptimizerSettings s;
  s.bounds = p.bounds();
  s.x0 = Eigen::VectorXd::Zero(p.dimension());  // the ball's centre
  s.initial_step = 0.1 * s.bounds.width();      // 2 per coordinate
  s.constraint_count = 1;
  s.seed = seed;
  s.max_evaluations = budget;
  s.options = std::move(options);
  return s;
}

double diagnostic(const Optimizer& o, const std::string& key) {
  for (const auto& [k, v] : o.diagnostics())
    if (k == key) return v;
  ADD_FAILURE() << "no diagnostic " << key;
  return std::nan("");
}

/// A testing::traced_run that also records the calibration's outcome (for kAlgo).
struct Trace : testing::Trace {
  long calibration_evaluations = -1;  // when the calibration ended
  double calibrated_sigma = std::nan("");
  double halvings = 0;
};

Trace trace(const std::string& algo, const Problem& problem, const OptimizerSettings& s) {
  Trace t;
  static_cast<testing::Trace&>(t) = testing::traced_run(algo, problem, s, [&](const Optimizer& opt) {
    if (algo == kAlgo && t.calibration_evaluations < 0 && diagnostic(opt, "calibrating") == 0.0) {
      t.calibration_evaluations = static_cast<long>(diagnostic(opt, "calibration_evaluations"));
      t.calibrated_sigma = diagnostic(opt, "calibrated_sigma");
      t.halvings = diagnostic(opt, "calibration_halvings");
    }
  });
  return t;
}

TEST(Cmaes11Calibrated, IsRegisteredAndNeedsAFeasibleStartEvaluatedConstraintsFirst) {
  EXPECT_EQ(testing::family_interface_mismatches(kAlgo), "");
}

TEST(Cmaes11Calibrated, RejectsAnInfeasibleStartAndBadOptions) {
  EXPECT_FALSE(testing::infeasible_start_accepted(kAlgo));
  const auto g07 = make_analytic_problem("g07");
  using nlohmann::json;
  EXPECT_EQ(testing::bad_options_accepted(
                kAlgo, *g07,
                {json{{"calibration_block", 0}}, json{{"calibration_block", 2.5}}, json{{"feasible_target", 0.0}},
                 json{{"feasible_target", 1.5}}, json{{"max_halvings", -1}}, json{{"sigma0", -1.0}},
                 json{{"beta", 2.0}}, json{{"no_such_key", 1.0}}}),
            "");
  EXPECT_NO_THROW(make_optimizer(kAlgo, testing::settings_for(*g07, 1, 1000, {{"beta", 0.01}, {"max_halvings", 4.0}})));
}

TEST(Cmaes11Calibrated, SequentialDecisionThresholds) {
  Cmaes11CalibrationParams p;
  EXPECT_EQ(p.feasible_needed(), 5);  // defaults: block 10, target 1/2
  EXPECT_EQ(p.infeasible_to_halve(), 6);
  p.block = 7;
  p.feasible_target = 0.3;
  EXPECT_EQ(p.feasible_needed(), 3);  // ⌈2.1⌉
  EXPECT_EQ(p.infeasible_to_halve(), 5);
  p.feasible_target = 1.0;
  EXPECT_EQ(p.feasible_needed(), 7);
  EXPECT_EQ(p.infeasible_to_halve(), 1);
}

// Without constraints every sample is feasible: the first block accepts σ0
// after ⌈0.5 · 10⌉ = 5 samples, and the main run is then exactly the plain
// (1+1) started at the best of those six points with σ0.
TEST(Cmaes11Calibrated, MainRunIsThePlainOnePlusOneFromTheBestCalibrationPoint) {
  const testing::SmoothFunction sphere(testing::SmoothFunction::Kind::kSphere, 6);
  OptimizerSettings s;
  s.bounds = sphere.bounds();
  s.x0 = Eigen::VectorXd::Constant(6, 1.0);  // 1 + z stays in [-5, 5] for these seeds' z
  s.initial_step = 0.1 * s.bounds.width();
  s.seed = 11;
  s.max_evaluations = 400;
  const Trace t = trace(kAlgo, sphere, s);
  EXPECT_EQ(t.calibration_evaluations, 6);
  EXPECT_EQ(t.halvings, 0.0);
  EXPECT_EQ(t.calibrated_sigma, 1.0);
  ASSERT_GE(t.asked.size(), 7u);
  // The calibration samples are x0 + σ0 · initial_step ∘ z with z from stream 1 of the seed.
  Eigen::VectorXd best = s.x0;
  for (int k = 0; k < 5; ++k) {
    Eigen::VectorXd z(6);
    Rng rng(candidate_seed(s.seed, static_cast<std::uint64_t>(k), 1));
    rng.fill_normal(z);
    const Eigen::VectorXd expected = s.x0 + s.initial_step.cwiseProduct(z);
    EXPECT_EQ(t.asked[static_cast<std::size_t>(k + 1)], expected) << k;
    if (expected.squaredNorm() < best.squaredNorm()) best = expected;
  }
  OptimizerSettings plain = s;
  plain.x0 = best;
  plain.max_evaluations = 400 - 6 + 1;
  const Trace p = trace("cmaes11-constrained", sphere, plain);
  ASSERT_EQ(p.asked.size() + 5, t.asked.size());
  for (std::size_t i = 1; i < p.asked.size(); ++i) ASSERT_EQ(p.asked[i], t.asked[i + 5]) << i;
  EXPECT_EQ(p.result.x_best, t.result.x_best);
  EXPECT_EQ(t.result.evaluations, 400);
}

// A ball of radius r around the start, in 10 dimensions: the feasible
// fraction at σ is P(σ · 2 · χ₁₀ <= r), which falls from 0.95 to 0.05 within
// a factor of about 2.3 in σ. The calibration must stop at a σ whose
// fraction (estimated here independently by Monte Carlo) is neither tiny nor
// the one of a σ twice as small, and it must end the calibration quickly.
TEST(Cmaes11Calibrated, CalibratesSigmaToTheFeasibleFractionAroundTheStart) {
  const int n = 10;
  const BallProblem ball(Eigen::VectorXd::Zero(n), 0.05);  // σ0 = 1 gives σ·‖s∘z‖ ≈ 6.2 ≫ r
  auto fraction = [&](double sigma) {
    Rng rng(12345);
    Eigen::VectorXd z(n);
    int inside = 0;
    for (int i = 0; i < 4000; ++i) {
      rng.fill_normal(z);
      inside += (sigma * 2.0 * z.norm() <= 0.05) ? 1 : 0;
    }
    return inside / 4000.0;
  };
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    const Trace t = trace(kAlgo, ball, ball_settings(ball, seed, 300));
    ASSERT_GT(t.calibration_evaluations, 0) << seed;
    EXPECT_EQ(t.calibrated_sigma, std::ldexp(1.0, -static_cast<int>(t.halvings))) << seed;
    EXPECT_GE(t.halvings, 5.0) << seed;  // 2^-5 still gives a feasible fraction < 1e-3
    EXPECT_GT(fraction(t.calibrated_sigma), 0.1) << seed << " σ " << t.calibrated_sigma;
    EXPECT_LT(fraction(2.0 * t.calibrated_sigma), 0.9) << seed << " σ " << t.calibrated_sigma;
    // A block takes at most 10 samples (5 feasible or 6 infeasible decide it), plus x0.
    EXPECT_LE(t.calibration_evaluations, 1 + 10 * (static_cast<long>(t.halvings) + 1)) << seed;
    EXPECT_TRUE(t.best_always_feasible) << seed;
  }
}

// When no σ down to σ0 · 2^-max_halvings finds feasible samples (only x0 is
// feasible), the calibration ends after (max_halvings + 1) rejected blocks
// and the best stays the feasible start.
TEST(Cmaes11Calibrated, EndsAfterMaxHalvingsWhenOnlyTheStartIsFeasible) {
  const BallProblem point(Eigen::VectorXd::Zero(4), 0.0);
  const Trace t = trace(kAlgo, point, ball_settings(point, 3, 200, {{"max_halvings", 4}}));
  EXPECT_EQ(t.halvings, 4.0);
  EXPECT_EQ(t.calibrated_sigma, 1.0 / 16.0);
  EXPECT_EQ(t.calibration_evaluations, 1 + 5 * 6);
  EXPECT_TRUE(t.best_always_feasible);
  EXPECT_EQ(t.result.x_best, Eigen::VectorXd::Zero(4));
  EXPECT_EQ(t.result.evaluations, 200);
}

TEST(Cmaes11Calibrated, MirrorsIntoTheBox) {
  const Bounds box{Eigen::Vector3d(-1.0, 0.0, 2.0), Eigen::Vector3d(1.0, 4.0, 3.0)};
  const Eigen::VectorXd y = mirrored_into_box(Eigen::Vector3d(1.5, -1.0, 5.25), box);
  EXPECT_DOUBLE_EQ(y[0], 0.5);   // 0.5 beyond the upper face
  EXPECT_DOUBLE_EQ(y[1], 1.0);   // 1 below the lower face
  EXPECT_DOUBLE_EQ(y[2], 2.75);  // 2.25 beyond: folded at 3, then at 2
  const Eigen::VectorXd inside = Eigen::Vector3d(0.25, 3.0, 2.5);
  EXPECT_EQ(mirrored_into_box(inside, box), inside);
  EXPECT_DOUBLE_EQ(mirrored_into_box(Eigen::Vector3d(-1.0 - 4.0 - 0.25, 0, 2), box)[0], -0.75);  // two widths + 0.25
}

// From a corner of the box (RB1's start lies on the upper bound in 5 of its
// 15 coordinates) an unconstrained problem keeps σ0: the samples leaving the
// box are mirrored into it, not counted as infeasible; every evaluated point
// lies in the box and the budget is exact.
TEST(Cmaes11Calibrated, SamplesLeavingTheBoxAreMirroredNotCountedInfeasible) {
  const testing::SmoothFunction sphere(testing::SmoothFunction::Kind::kSphere, 3);
  OptimizerSettings s;
  s.bounds = sphere.bounds();
  s.x0 = Eigen::VectorXd::Constant(3, -5.0);  // a corner: 1/8 of the unmirrored samples in the box
  s.initial_step = 0.1 * s.bounds.width();
  s.seed = 5;
  s.max_evaluations = 300;
  testing::AuditedProblem audited(sphere);
  const Trace t = trace(kAlgo, audited, s);
  EXPECT_FALSE(audited.any_outside_box());
  EXPECT_EQ(t.result.evaluations, 300);
  EXPECT_EQ(static_cast<long>(t.asked.size()), 300);
  EXPECT_EQ(t.calibration_evaluations, 6);
  EXPECT_EQ(t.calibrated_sigma, 1.0);
  for (int k = 0; k < 5; ++k) {
    Eigen::VectorXd z(3);
    Rng rng(candidate_seed(s.seed, static_cast<std::uint64_t>(k), 1));
    rng.fill_normal(z);
    EXPECT_EQ(t.asked[static_cast<std::size_t>(k + 1)], mirrored_into_box(s.x0 + s.initial_step.cwiseProduct(z), s.bounds));
  }
}

TEST(Cmaes11Calibrated, SameSeedSameRunBitwiseAndSeedsMatter) {
  const auto g07 = make_analytic_problem("g07");
  const Trace a = trace(kAlgo, *g07, testing::settings_for(*g07, 21, 1500));
  const Trace b = trace(kAlgo, *g07, testing::settings_for(*g07, 21, 1500));
  const Trace c = trace(kAlgo, *g07, testing::settings_for(*g07, 22, 1500));
  EXPECT_EQ(testing::result_bits(a.result), testing::result_bits(b.result));
  EXPECT_EQ(a.asked, b.asked);
  EXPECT_NE(a.result.x_best, c.result.x_best);
  EXPECT_TRUE(a.best_always_feasible);
}

TEST(Cmaes11Calibrated, CheckpointedRunEqualsUninterruptedRunBitwise) {
  // Checkpoints inside the calibration and inside the main run, once between
  // tell() and ask() and once between ask() and tell().
  const BallProblem ball(Eigen::VectorXd::Zero(6), 0.3);
  EXPECT_EQ(testing::checkpoint_mismatches(kAlgo, ball, ball_settings(ball, 8, 600), {3, 200},
                                           [](const Optimizer& first, int tells) {
                                             EXPECT_EQ(diagnostic(first, "calibrating"), tells == 3 ? 1.0 : 0.0);
                                           }),
            "");
}

TEST(Cmaes11Calibrated, SetStateRejectsAForeignState) {
  EXPECT_EQ(testing::foreign_state_accepted(kAlgo, "cmaes11-constrained"), "");
  const auto g07 = make_analytic_problem("g07");
  auto a = make_optimizer(kAlgo, testing::settings_for(*g07, 1, 100));
  nlohmann::json broken = a->state();
  broken.erase("phase");
  EXPECT_THROW(a->set_state(broken), std::invalid_argument);
  broken = a->state();
  broken["phase"] = 7;
  EXPECT_THROW(a->set_state(broken), std::invalid_argument);
}

// Reaches the known optima of the analytic suite from the feasible start,
// parent feasible at every iteration, never outside the box (8 seeds; the
// criterion of the (1+1)'s acceptance study).
TEST(Cmaes11Calibrated, SolvesTheAnalyticSuiteFromTheFeasibleStart) {
  EXPECT_EQ(testing::analytic_suite_shortfalls(kAlgo), "");
}

}  // namespace
}  // namespace safeprio::optimize
