#include "safeprio/control/unified_framework.hpp"

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <random>

namespace safeprio::control {
namespace {

struct Problem {
  Eigen::MatrixXd M, A;
  Eigen::VectorXd b;
};

// A random SPD inertia (condition about 1e2) and a random task.
Problem random_problem(int m, int n, unsigned seed, int rank = -1) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> normal;
  auto randn = [&](int r, int c) { return Eigen::MatrixXd::NullaryExpr(r, c, [&] { return normal(gen); }); };
  Problem p;
  const Eigen::MatrixXd R = randn(n, n);
  p.M = R * R.transpose() + 0.5 * Eigen::MatrixXd::Identity(n, n);
  if (rank < 0 || rank >= m) {
    p.A = randn(m, n);
  } else {
    p.A = randn(m, rank) * randn(rank, n);  // rank-deficient like the elbow Jacobian
  }
  p.b = randn(m, 1);
  return p;
}

Eigen::VectorXd solve(const Problem& p, Metric metric, double lambda, int* rank = nullptr) {
  const int n = static_cast<int>(p.M.rows());
  InertiaFactor factor(n);
  EXPECT_TRUE(factor.factor(p.M));
  UnifiedFrameworkSolver solver(static_cast<int>(p.A.rows()), n, {metric, lambda, 1e-10});
  Eigen::VectorXd u(n);
  solver.solve(p.M, factor, p.A, p.b, false, u);
  if (rank) *rank = solver.last_rank();
  return u;
}

// N⁻¹ for each metric, written from its definition.
Eigen::MatrixXd metric_inverse(const Eigen::MatrixXd& M, Metric metric) {
  switch (metric) {
    case Metric::kAuthors: return M * M;
    case Metric::kInertia: return M;
    case Metric::kIdentity: return Eigen::MatrixXd::Identity(M.rows(), M.cols());
  }
  return {};
}

// The paper's regularized closed form, evaluated with dense inverses:
// u = N⁻¹ M̃ᵀ (λ I + M̃ N⁻¹ M̃ᵀ)⁻¹ b, M̃ = A M⁻¹.
Eigen::VectorXd direct_regularized(const Problem& p, Metric metric, double lambda) {
  const Eigen::MatrixXd Mt = p.A * p.M.inverse();
  const Eigen::MatrixXd W = metric_inverse(p.M, metric);
  const Eigen::MatrixXd G = lambda * Eigen::MatrixXd::Identity(p.A.rows(), p.A.rows()) + Mt * W * Mt.transpose();
  return W * Mt.transpose() * G.inverse() * p.b;
}

class EveryMetric : public ::testing::TestWithParam<Metric> {};

TEST_P(EveryMetric, RegularizedFormEqualsDirectEvaluationOfFormula) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const Problem p = random_problem(3, 7, seed);
    for (double lambda : {1e-3, 0.1, 10.0}) {
      const Eigen::VectorXd expected = direct_regularized(p, GetParam(), lambda);
      EXPECT_LT((solve(p, GetParam(), lambda) - expected).norm(), 1e-10 * (1 + expected.norm()))
          << "seed " << seed << " lambda " << lambda;
    }
  }
}

TEST_P(EveryMetric, FullRankLambdaZeroRealizesTheTaskExactly) {
  // The UF torque makes the task hold: A M⁻¹ u = b (f compensated separately).
  const Problem p = random_problem(3, 7, 11);
  const Eigen::VectorXd u = solve(p, GetParam(), 0.0);
  EXPECT_LT((p.A * p.M.llt().solve(u) - p.b).norm(), 1e-10);
}

TEST_P(EveryMetric, LambdaToZeroLimitIsThePseudoInverseForm) {
  for (int rank : {3, 2}) {
    const Problem p = random_problem(3, 7, 21 + rank, rank);
    const Eigen::VectorXd u0 = solve(p, GetParam(), 0.0);
    double previous = std::numeric_limits<double>::infinity();
    for (double lambda : {1e-2, 1e-4, 1e-6}) {
      const double gap = (solve(p, GetParam(), lambda) - u0).norm();
      EXPECT_LT(gap, previous) << "rank " << rank << " lambda " << lambda;  // converges monotonically
      previous = gap;
    }
    EXPECT_LT(previous, 1e-4 * u0.norm()) << "rank " << rank;  // O(λ/σ_min²)
  }
}

INSTANTIATE_TEST_SUITE_P(Metrics, EveryMetric,
                         ::testing::Values(Metric::kAuthors, Metric::kInertia, Metric::kIdentity),
                         [](const ::testing::TestParamInfo<Metric>& p) { return std::string(metric_name(p.param)); });

TEST(UnifiedFramework, AuthorsFormIsInertiaTimesPseudoInverseOfRankDeficientTask) {
  // Rank 2 of 3 rows, like the LWR elbow: Jᵀ(JJᵀ)⁻¹ does not exist, A⁺ does.
  const Problem p = random_problem(3, 7, 5, 2);
  int rank = 0;
  const Eigen::VectorXd u = solve(p, Metric::kAuthors, 0.0, &rank);
  EXPECT_EQ(rank, 2);
  const Eigen::MatrixXd pinv = p.A.completeOrthogonalDecomposition().pseudoInverse();
  EXPECT_LT((u - p.M * pinv * p.b).norm(), 1e-10 * (p.M * pinv * p.b).norm());
}

TEST(UnifiedFramework, InertiaMetricLambdaZeroIsOperationalSpaceTorque) {
  // Khatib: u = Aᵀ (A M⁻¹ Aᵀ)⁻¹ b for a full-row-rank task.
  const Problem p = random_problem(3, 7, 8);
  const Eigen::VectorXd expected = p.A.transpose() * (p.A * p.M.inverse() * p.A.transpose()).inverse() * p.b;
  EXPECT_LT((solve(p, Metric::kInertia, 0.0) - expected).norm(), 1e-9 * expected.norm());
}

TEST(UnifiedFramework, ToleranceDecidesTheRank) {
  Problem p = random_problem(3, 7, 9);
  p.A.row(2) = p.A.row(0) + 1e-13 * p.A.row(1);  // numerically rank 2 with σ₃/σ₁ ≈ 1e-14
  int rank = 0;
  const Eigen::VectorXd u = solve(p, Metric::kAuthors, 0.0, &rank);
  EXPECT_EQ(rank, 2);
  EXPECT_TRUE(u.allFinite());
  EXPECT_LT(u.norm(), 1e3 * p.M.norm() * p.b.norm());
}

TEST(UnifiedFramework, IdentityTaskShortcutMatchesGeneralPath) {
  Problem p = random_problem(7, 7, 3);
  p.A.setIdentity();
  InertiaFactor factor(7);
  ASSERT_TRUE(factor.factor(p.M));
  UnifiedFrameworkSolver solver(7, 7, {});
  Eigen::VectorXd fast(7), general(7);
  solver.solve(p.M, factor, p.A, p.b, true, fast);
  solver.solve(p.M, factor, p.A, p.b, false, general);
  EXPECT_LT((fast - p.M * p.b).norm(), 1e-12 * fast.norm());
  EXPECT_LT((fast - general).norm(), 1e-10 * fast.norm());
}

TEST(UnifiedFramework, RejectsBadSettings) {
  EXPECT_THROW(UnifiedFrameworkSolver(3, 7, {Metric::kAuthors, -1.0, 1e-10}), std::invalid_argument);
  EXPECT_THROW(UnifiedFrameworkSolver(3, 7, {Metric::kAuthors, 0.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(parse_metric("inverse"), std::invalid_argument);
  EXPECT_EQ(parse_metric("inertia"), Metric::kInertia);
}

}  // namespace
}  // namespace safeprio::control
