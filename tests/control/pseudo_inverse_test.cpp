// The QR-based X⁺ b against the two properties that define the Moore–Penrose
// solution (the residual is orthogonal to range(X); y lies in the row space
// of X, i.e. is orthogonal to null(X), both taken from an SVD), and against
// Eigen's complete orthogonal decomposition as an independent implementation.
#include "safeprio/control/pseudo_inverse.hpp"

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <limits>
#include <random>

namespace safeprio::control {
namespace {

Eigen::MatrixXd randn(std::mt19937& gen, int rows, int cols) {
  std::normal_distribution<double> normal;
  return Eigen::MatrixXd::NullaryExpr(rows, cols, [&] { return normal(gen); });
}

// X of the given shape and exact rank (a product of rank-r factors).
Eigen::MatrixXd matrix_of_rank(std::mt19937& gen, int rows, int cols, int rank) {
  if (rank >= std::min(rows, cols)) return randn(gen, rows, cols);
  return randn(gen, rows, rank) * randn(gen, rank, cols);
}

struct Case {
  int rows, cols, rank;
};

class Shapes : public ::testing::TestWithParam<Case> {};

TEST_P(Shapes, SolutionIsTheMinimumNormLeastSquaresOne) {
  const Case c = GetParam();
  std::mt19937 gen(100 + 10 * c.rows + c.cols + 1000 * c.rank);
  PseudoInverseSolver solver(c.rows, c.cols, 1e-10);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::MatrixXd X = matrix_of_rank(gen, c.rows, c.cols, c.rank);
    const Eigen::VectorXd b = randn(gen, c.rows, 1);
    Eigen::VectorXd y(c.cols);
    ASSERT_EQ(solver.solve(X, b, y), c.rank) << "trial " << trial;

    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(X, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const double scale = svd.singularValues()(0) * (1.0 + b.norm()) + 1.0;
    // Least squares: Xᵀ (X y − b) = 0.
    EXPECT_LT((X.transpose() * (X * y - b)).norm(), 1e-12 * scale * scale) << "trial " << trial;
    // Minimum norm: no component along the null-space directions of X.
    const Eigen::MatrixXd null_space = svd.matrixV().rightCols(c.cols - c.rank);
    EXPECT_LT((null_space.transpose() * y).norm(), 1e-12 * (1.0 + y.norm())) << "trial " << trial;
    // Independent implementation.
    const Eigen::VectorXd reference = X.completeOrthogonalDecomposition().pseudoInverse() * b;
    EXPECT_LT((y - reference).norm(), 1e-9 * (1.0 + reference.norm())) << "trial " << trial;
  }
}

INSTANTIATE_TEST_SUITE_P(PseudoInverse, Shapes,
                         ::testing::Values(Case{3, 7, 3}, Case{3, 7, 2}, Case{3, 7, 1}, Case{6, 7, 6}, Case{6, 7, 4},
                                           Case{7, 7, 7}, Case{7, 7, 5}, Case{1, 7, 1}, Case{7, 3, 3}, Case{7, 3, 2}),
                         [](const ::testing::TestParamInfo<Case>& p) {
                           return std::to_string(p.param.rows) + "x" + std::to_string(p.param.cols) + "_rank" +
                                  std::to_string(p.param.rank);
                         });

TEST(PseudoInverse, ElbowLikeJacobianWithStructuralZerosHasRankTwo) {
  // The LWR elbow point depends on joints 1 and 2 only (docs/PAPER.md §5.5).
  std::mt19937 gen(5);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(3, 7);
  J.leftCols(2) = randn(gen, 3, 2);
  const Eigen::Vector3d b(0.3, -0.2, 0.5);
  PseudoInverseSolver solver(3, 7, 1e-10);
  Eigen::VectorXd y(7);
  EXPECT_EQ(solver.solve(J, b, y), 2);
  EXPECT_EQ(y.tail(5).norm(), 0.0);  // nothing leaks into joints that cannot move the point
  const Eigen::Vector2d expected = J.leftCols(2).colPivHouseholderQr().solve(b);  // full-rank LS in 2 unknowns
  EXPECT_LT((y.head(2) - expected).norm(), 1e-12 * expected.norm());
}

TEST(PseudoInverse, ColumnsAtRoundingLevelCountAsZero) {
  // The LWR elbow point lies on joint 3's axis: that Jacobian column is zero
  // in exact arithmetic and about 1e-17 as computed. It must act like the
  // exact zero (rank 2, y exactly 0 there), not add a rank-3 direction.
  std::mt19937 gen(6);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(3, 7);
  J.leftCols(2) = randn(gen, 3, 2);
  J.col(2) << 2.5e-33, -1.1e-17, 0.0;
  const Eigen::Vector3d b(0.3, -0.2, 0.5);
  PseudoInverseSolver solver(3, 7, 1e-10);
  Eigen::VectorXd y(7);
  EXPECT_EQ(solver.solve(J, b, y), 2);
  EXPECT_EQ(y.tail(5).norm(), 0.0);
  const Eigen::Vector2d expected = J.leftCols(2).colPivHouseholderQr().solve(b);
  EXPECT_LT((y.head(2) - expected).norm(), 1e-12 * expected.norm());
  // A small column above the pivot tolerance (1e-8 relative) is a real direction.
  J.col(2) << 1e-8, -2e-8, 0.5e-8;
  EXPECT_EQ(solver.solve(J, b, y), 3);
  EXPECT_NE(y(2), 0.0);
  // The drop follows the tolerance: a 1e-17 column that alone spans the third
  // row is cut by the default tolerance (as the QR would cut it) and kept by
  // a tolerance below the rounding level.
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(3, 7);
  D(0, 0) = 1.0;
  D(1, 1) = 1.0;
  D(2, 2) = 1e-17;
  EXPECT_EQ(solver.solve(D, b, y), 2);
  EXPECT_EQ(y(2), 0.0);
  PseudoInverseSolver strict(3, 7, 1e-20);
  EXPECT_EQ(strict.solve(D, b, y), 3);
  EXPECT_NEAR(y(2), 0.5e17, 1e3);
}

TEST(PseudoInverse, FewerColumnsThanRowsMatchTheSvdAcrossConditioning) {
  // One or two nonzero columns under more rows: the least-squares solution is
  // unique; the column normal equations take κ² ≤ 10⁶, the QR the rest.
  std::mt19937 gen(44);
  for (int rows : {3, 6}) {
    for (int used : {1, 2}) {
      for (double kappa : {1.0, 30.0, 999.0, 3000.0, 1e6}) {
        const Eigen::MatrixXd U = Eigen::MatrixXd(randn(gen, rows, rows)).householderQr().householderQ();
        const Eigen::MatrixXd V = Eigen::MatrixXd(randn(gen, used, used)).householderQr().householderQ();
        Eigen::MatrixXd S = Eigen::MatrixXd::Zero(rows, used);
        S(0, 0) = 1.0;
        if (used == 2) S(1, 1) = 1.0 / kappa;
        Eigen::MatrixXd X = Eigen::MatrixXd::Zero(rows, 7);
        const Eigen::MatrixXd block = U * S * V.transpose();
        for (int k = 0; k < used; ++k) X.col(2 * k + 1) = block.col(k);  // columns 1 and 3, the rest zero
        const Eigen::VectorXd b = randn(gen, rows, 1);
        PseudoInverseSolver solver(rows, 7, 1e-10);
        Eigen::VectorXd y(7);
        ASSERT_EQ(solver.solve(X, b, y), used) << rows << " " << used << " " << kappa;
        const Eigen::JacobiSVD<Eigen::MatrixXd> svd(X, Eigen::ComputeThinU | Eigen::ComputeThinV);
        Eigen::VectorXd inv = svd.singularValues();
        for (Eigen::Index i = 0; i < inv.size(); ++i) inv(i) = inv(i) > 1e-10 * inv(0) ? 1.0 / inv(i) : 0.0;
        const Eigen::VectorXd reference = svd.matrixV() * inv.asDiagonal() * svd.matrixU().transpose() * b;
        const double k2 = used == 2 ? kappa * kappa : 1.0;
        EXPECT_LT((y - reference).norm(), (1e-15 * k2 + 1e-13) * (1.0 + reference.norm()))
            << rows << " " << used << " " << kappa;
        for (int j : {0, 2, 4, 5, 6}) EXPECT_EQ(y(j), 0.0);
      }
    }
  }
}

TEST(PseudoInverse, HandComputedDiagonalCase) {
  // X = diag(2, 0) padded: X⁺ = diag(1/2, 0).
  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(2, 3);
  X(0, 0) = 2.0;
  PseudoInverseSolver solver(2, 3, 1e-10);
  Eigen::VectorXd y(3);
  EXPECT_EQ(solver.solve(X, Eigen::Vector2d(3.0, 5.0), y), 1);
  EXPECT_DOUBLE_EQ(y(0), 1.5);
  EXPECT_EQ(y(1), 0.0);
  EXPECT_EQ(y(2), 0.0);
}

TEST(PseudoInverse, ToleranceCutsDirectionsBelowItAndKeepsThoseAbove) {
  std::mt19937 gen(8);
  const Eigen::MatrixXd U = Eigen::MatrixXd(randn(gen, 3, 3)).householderQr().householderQ();
  const Eigen::MatrixXd V = Eigen::MatrixXd(randn(gen, 7, 7)).householderQr().householderQ();
  for (double sigma3 : {1e-14, 1e-6}) {
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(3, 7);
    S.diagonal() << 1.0, 0.5, sigma3;
    const Eigen::MatrixXd X = U * S * V.transpose();
    PseudoInverseSolver solver(3, 7, 1e-10);
    Eigen::VectorXd y(7);
    const int rank = solver.solve(X, U.col(2), y);  // b along the weakest direction
    if (sigma3 < 1e-10) {
      EXPECT_EQ(rank, 2);
      EXPECT_LT(y.norm(), 1e-3);  // the cut direction contributes nothing (not 1e14)
    } else {
      EXPECT_EQ(rank, 3);
      EXPECT_NEAR(y.norm(), 1.0 / sigma3, 1e-6 / sigma3);
    }
  }
}

TEST(PseudoInverse, ZeroMatrixGivesZero) {
  PseudoInverseSolver solver(3, 7, 1e-10);
  Eigen::VectorXd y = Eigen::VectorXd::Ones(7);
  EXPECT_EQ(solver.solve(Eigen::MatrixXd::Zero(3, 7), Eigen::Vector3d(1, 2, 3), y), 0);
  EXPECT_EQ(y.norm(), 0.0);
}

TEST(PseudoInverse, BothPathsAgreeWithTheSvdOnEitherSideOfTheConditionBound) {
  // κ(X) from 1 to 10⁵: the normal equations take the well-conditioned ones
  // (bound κ² ≤ 10⁶), the QR the rest; both must give X⁺ b to rounding.
  std::mt19937 gen(34);
  const Eigen::MatrixXd U = Eigen::MatrixXd(randn(gen, 3, 3)).householderQr().householderQ();
  const Eigen::MatrixXd V = Eigen::MatrixXd(randn(gen, 17, 17)).householderQr().householderQ();
  PseudoInverseSolver solver(3, 17, 1e-10);
  for (double kappa : {1.0, 10.0, 300.0, 1000.0, 3000.0, 1e5}) {
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(3, 17);
    S.diagonal() << 1.0, std::sqrt(1.0 / kappa), 1.0 / kappa;
    const Eigen::MatrixXd X = U * S * V.transpose();
    const Eigen::VectorXd b = randn(gen, 3, 1);
    Eigen::VectorXd y(17);
    ASSERT_EQ(solver.solve(X, b, y), 3) << kappa;
    const Eigen::VectorXd reference = V * S.transpose().cwiseInverse().unaryExpr([](double v) {
      return std::isfinite(v) ? v : 0.0;
    }) * U.transpose() * b;
    // Rounding of either method grows with κ (QR) or κ² (normal equations, κ² ≤ 10⁶).
    EXPECT_LT((y - reference).norm(), 1e-15 * kappa * kappa * reference.norm() + 1e-13 * reference.norm()) << kappa;
    EXPECT_LT((y - reference).norm(), 1e-9 * reference.norm()) << kappa;
  }
}

TEST(PseudoInverse, NonFiniteMatrixGivesNaNNotASilentZero) {
  PseudoInverseSolver solver(3, 7, 1e-10);
  Eigen::MatrixXd X = Eigen::MatrixXd::Ones(3, 7);
  Eigen::VectorXd y(7);
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(), 1e300}) {
    X(1, 4) = bad;  // 1e300 overflows the squared column norm
    y.setZero();
    EXPECT_EQ(solver.solve(X, Eigen::Vector3d(1, 2, 3), y), 0);
    EXPECT_TRUE(y.array().isNaN().all()) << bad;
  }
}

TEST(PseudoInverse, RankDeficientRowsMatchTheSvdPseudoInverseAtEveryPivotOrder) {
  // Rank-2 systems whose dependent row sits first, in the middle or last, so
  // the pivoting has to move it and the least-squares branch sees every
  // permutation; compared with an SVD-built X⁺.
  std::mt19937 gen(21);
  PseudoInverseSolver solver(3, 17, 1e-10);
  for (int dependent = 0; dependent < 3; ++dependent) {
    Eigen::MatrixXd X = randn(gen, 3, 17);
    X.row(dependent) = 0.7 * X.row((dependent + 1) % 3) - 1.3 * X.row((dependent + 2) % 3);
    const Eigen::VectorXd b = randn(gen, 3, 1);
    Eigen::VectorXd y(17);
    ASSERT_EQ(solver.solve(X, b, y), 2);
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(X, Eigen::ComputeThinU | Eigen::ComputeThinV);
    Eigen::VectorXd inv = svd.singularValues();
    for (Eigen::Index i = 0; i < inv.size(); ++i) inv(i) = inv(i) > 1e-10 * inv(0) ? 1.0 / inv(i) : 0.0;
    const Eigen::VectorXd reference = svd.matrixV() * inv.asDiagonal() * svd.matrixU().transpose() * b;
    EXPECT_LT((y - reference).norm(), 1e-12 * (1.0 + reference.norm())) << "dependent row " << dependent;
  }
}

TEST(PseudoInverse, RejectsBadSizesAndTolerances) {
  EXPECT_THROW(PseudoInverseSolver(0, 7, 1e-10), std::invalid_argument);
  EXPECT_THROW(PseudoInverseSolver(3, 7, 0.0), std::invalid_argument);
  EXPECT_THROW(PseudoInverseSolver(3, 7, 1.0), std::invalid_argument);
}

}  // namespace
}  // namespace safeprio::control
