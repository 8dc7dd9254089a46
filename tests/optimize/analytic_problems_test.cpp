// The analytic suite against its published optima, checked independently:
// value, feasibility, first-order optimality (KKT by finite differences) and a
// local probe, plus the published and found starts.
#include "safeprio/optimize/analytic_problems.hpp"
#include "safeprio/optimize/feasible_start.hpp"

#include <gtest/gtest.h>

#include <Eigen/QR>

#include <cmath>
#include <random>

namespace safeprio::optimize {
namespace {

Evaluation full(const Problem& p, const Eigen::VectorXd& x) { return p.evaluate(x, EvaluationMode::kFull); }

// Central-difference gradient of the objective (j < 0) or of constraint j.
Eigen::VectorXd gradient(const Problem& p, const Eigen::VectorXd& x, int j) {
  Eigen::VectorXd grad(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double h = 1e-6 * std::max(1.0, std::abs(x[i]));
    Eigen::VectorXd plus = x, minus = x;
    plus[i] += h;
    minus[i] -= h;
    const Evaluation ep = full(p, plus), em = full(p, minus);
    const double vp = j < 0 ? ep.f : ep.g[static_cast<std::size_t>(j)];
    const double vm = j < 0 ? em.f : em.g[static_cast<std::size_t>(j)];
    grad[i] = (vp - vm) / (2.0 * h);
  }
  return grad;
}

// Magnitude of constraint j's first-order terms at x: 1 + Σ_i |x_i ∂g_j/∂x_i|.
// x* is stored in double, so a constraint active at x* evaluates to about
// round-off × this scale, not to 0 (used to find the active set).
double constraint_scale(const Problem& p, const Eigen::VectorXd& x, int j) {
  return 1.0 + (x.array() * gradient(p, x, j).array()).abs().sum();
}

constexpr double kTol = 1e-6;

class AnalyticProblemTest : public ::testing::TestWithParam<std::string> {};

// x* is a solution, not a rounded neighbour of one: every constraint holds at
// x* to 1e-9 ABSOLUTE (in double arithmetic, as the optimizers see it; no
// scaling by the size of the constraint's terms), and f(x*) = f* to 1e-9
// relative. m1 and the success test measure against this point.
TEST_P(AnalyticProblemTest, OptimumIsFeasibleAbsolutelyAndHasItsValue) {
  const auto p = make_analytic_problem(GetParam());
  ASSERT_TRUE(p->optimum() && p->optimal_value());
  const Eigen::VectorXd x = *p->optimum();
  const double f_star = *p->optimal_value();
  ASSERT_EQ(x.size(), p->dimension());
  EXPECT_TRUE(p->bounds().contains(x));
  const Evaluation e = full(*p, x);
  ASSERT_EQ(static_cast<int>(e.g.size()), p->constraint_count());
  EXPECT_LE(std::abs(e.f - f_star), 1e-9 * std::abs(f_star)) << "f(x*) = " << e.f;
  for (int j = 0; j < p->constraint_count(); ++j) {
    EXPECT_LE(e.g[static_cast<std::size_t>(j)], 1e-9) << "g" << j + 1;
  }
}

// KKT: with A the constraints active at x* (|g_j| <= 1e-6 scale_j) and the
// active box faces, ∇f + Σ λ_j ∇g_j = 0 must hold with λ >= 0. Farkas: then no
// direction is both linearly feasible and improving.
TEST_P(AnalyticProblemTest, OptimumSatisfiesKkt) {
  const auto p = make_analytic_problem(GetParam());
  const Eigen::VectorXd x = *p->optimum();
  const Bounds box = p->bounds();
  const Evaluation e = full(*p, x);
  std::vector<Eigen::VectorXd> active;
  for (int j = 0; j < p->constraint_count(); ++j) {
    if (std::abs(e.g[static_cast<std::size_t>(j)]) <= kTol * constraint_scale(*p, x, j)) {
      active.push_back(gradient(*p, x, j));
    }
  }
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double scale = 1e-9 * box.width()[i];
    if (x[i] - box.lower[i] <= scale) active.push_back(-Eigen::VectorXd::Unit(x.size(), i));
    if (box.upper[i] - x[i] <= scale) active.push_back(Eigen::VectorXd::Unit(x.size(), i));
  }
  ASSERT_FALSE(active.empty()) << "every problem of the suite has its optimum on the boundary";
  Eigen::MatrixXd G(x.size(), static_cast<Eigen::Index>(active.size()));
  for (std::size_t k = 0; k < active.size(); ++k) G.col(static_cast<Eigen::Index>(k)) = active[k];
  const Eigen::VectorXd grad_f = gradient(*p, x, -1);
  const Eigen::VectorXd lambda = G.colPivHouseholderQr().solve(-grad_f);
  const double residual = (grad_f + G * lambda).norm();
  EXPECT_LE(residual, 1e-4 * grad_f.norm()) << "stationarity, λ = " << lambda.transpose();
  EXPECT_GE(lambda.minCoeff(), -1e-6 * lambda.cwiseAbs().maxCoeff()) << "λ = " << lambda.transpose();
}

// Second check, zeroth order: no feasible point in a small box around x*
// (radius 1e-4 of the box width) is better than f* by more than the tolerance.
// At a vertex of several active constraints (g10: six) feasible neighbours are
// rare, so sampling goes on until 50 of them were checked.
TEST_P(AnalyticProblemTest, NoFeasibleNeighbourIsBetter) {
  const auto p = make_analytic_problem(GetParam());
  const Eigen::VectorXd x = *p->optimum();
  const double f_star = *p->optimal_value();
  const Bounds box = p->bounds();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  int feasible = 0;
  Eigen::VectorXd y(x.size());
  for (long k = 0; k < 4'000'000 && feasible < 50; ++k) {
    for (Eigen::Index i = 0; i < y.size(); ++i) y[i] = x[i] + 1e-4 * box.width()[i] * unit(rng);
    y = y.cwiseMax(box.lower).cwiseMin(box.upper);
    const Evaluation e = full(*p, y);
    if (!e.feasible()) continue;
    ++feasible;
    EXPECT_GE(e.f, f_star - kTol * std::max(1.0, std::abs(f_star))) << "at " << y.transpose();
  }
  EXPECT_EQ(feasible, 50) << "too few feasible neighbours to probe";
}

TEST_P(AnalyticProblemTest, StartIsFeasibleAndDeterministic) {
  const auto p = make_analytic_problem(GetParam());
  const Eigen::VectorXd x0 = feasible_start(*p);
  EXPECT_TRUE(p->bounds().contains(x0));
  EXPECT_TRUE(full(*p, x0).feasible()) << x0.transpose();
  EXPECT_EQ(feasible_start(*p), x0);
  if (!p->published_start()) {
    const auto found = find_feasible_start(*p);
    ASSERT_TRUE(found);
    EXPECT_EQ(*found, x0);
  }
}

TEST_P(AnalyticProblemTest, ConstraintsFirstSkipsObjectiveOnlyWhenInfeasible) {
  const auto p = make_analytic_problem(GetParam());
  const Eigen::VectorXd x0 = feasible_start(*p);
  const Evaluation first = p->evaluate(x0, EvaluationMode::kConstraintsFirst);
  EXPECT_TRUE(first.objective_evaluated);
  EXPECT_EQ(first.f, full(*p, x0).f);
  // An infeasible point: the box corner that most violates some constraint.
  const Bounds box = p->bounds();
  for (const Eigen::VectorXd& corner : {box.lower, box.upper}) {
    const Evaluation e = p->evaluate(corner, EvaluationMode::kConstraintsFirst);
    if (e.feasible()) continue;
    EXPECT_FALSE(e.objective_evaluated);
    EXPECT_TRUE(std::isnan(e.f));
    EXPECT_EQ(e.g, full(*p, corner).g);
  }
}

INSTANTIATE_TEST_SUITE_P(Suite, AnalyticProblemTest, ::testing::ValuesIn(analytic_problem_names()),
                         [](const ::testing::TestParamInfo<std::string>& param_info) {
                           std::string name = param_info.param;
                           for (char& c : name) c = (c == '.') ? '_' : c;
                           return "p" + name;
                         });

TEST(AnalyticProblems, DimensionsAndConstraintCounts) {
  const std::vector<std::tuple<std::string, int, int>> expected = {
      {"g06", 2, 2}, {"g07", 10, 8}, {"g09", 7, 4}, {"g10", 8, 6},
      {"HB", 5, 6},  {"TR2", 2, 1},  {"2.40", 5, 6}, {"2.41", 5, 6}};
  std::vector<std::string> names;
  for (const auto& [name, n, m] : expected) {
    names.push_back(name);
    const auto p = make_analytic_problem(name);
    EXPECT_EQ(p->name(), name);
    EXPECT_EQ(p->dimension(), n) << name;
    EXPECT_EQ(p->constraint_count(), m) << name;
    EXPECT_EQ(p->bounds().lower.size(), n);
    EXPECT_TRUE((p->bounds().lower.array() < p->bounds().upper.array()).all());
  }
  EXPECT_EQ(analytic_problem_names(), names);
}

TEST(AnalyticProblems, AuthorsStartsAreThePublishedOnes) {
  EXPECT_EQ(*make_analytic_problem("g09")->published_start(), Eigen::VectorXd::Zero(7));
  Eigen::VectorXd hb(5);
  hb << 90, 35, 36, 36, 36;
  EXPECT_EQ(*make_analytic_problem("HB")->published_start(), hb);
  const Eigen::VectorXd g07 = *make_analytic_problem("g07")->published_start();
  EXPECT_EQ(g07.size(), 10);
  EXPECT_DOUBLE_EQ(g07[0], 2.2222);
  for (const char* name : {"g06", "g10", "2.40", "2.41"}) {
    EXPECT_FALSE(make_analytic_problem(name)->published_start()) << name;
  }
}

TEST(AnalyticProblems, HimmelblauUsesTheCoefficientMatchingItsOptimum) {
  // h1 = 85.334407 + 0.0056858 x2 x5 + 0.0006262 x1 x4 − 0.0022053 x3 x5 is at its
  // upper limit 92 at x*: with Himmelblau's 0.00026 it would be 2.6 below.
  const auto p = make_analytic_problem("HB");
  const Evaluation e = full(*p, *p->optimum());
  EXPECT_NEAR(e.g[0], 0.0, 1e-5);
}

TEST(AnalyticProblems, RejectsUnknownNamesAndWrongDimensions) {
  try {
    make_analytic_problem("g08");
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("g08"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("HB"), std::string::npos);
  }
  const auto p = make_analytic_problem("g07");
  EXPECT_THROW(p->evaluate(Eigen::VectorXd::Zero(3), EvaluationMode::kFull), std::invalid_argument);
}

}  // namespace
}  // namespace safeprio::optimize
