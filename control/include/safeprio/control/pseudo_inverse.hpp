// Minimum-norm solution y = X⁺ b of a small system, as the λ = 0 branch of
// the UF torque needs it every control step (docs/PAPER.md §1.3, §5.5: the LWR
// elbow Jacobian always has rank 2, so X⁺ must be a true, rank-revealing
// pseudo-inverse; Jᵀ(J Jᵀ)⁻¹ blows up there).
//
// Fast path, the normal equations: y = Xᵀ (X Xᵀ)⁻¹ b by an L D Lᵀ
// (square-root-free Cholesky) factorization of the m × m Gram matrix (for
// m = 3, the position tasks, by its adjugate: one division instead of three
// in a row, the same accuracy under the same bound), taken
// only when X provably has full row rank and κ(X)² ≤ 10⁶ (a bound from det
// and trace of X Xᵀ, in pseudo_inverse.cpp): then squaring the condition
// number costs at most about 10⁻¹⁰ relative rounding (κ² × 2⁻⁵³), and the
// result is X⁺ b to that accuracy. Every other X (rank
// deficient, ill-conditioned, m > 6 rows, more rows than columns) goes the
// rank-revealing way:
//
// Method: column-pivoted Householder QR of Xᵀ (n × m), Xᵀ P = Q R (LAPACK's
// xGEQP3 in its unblocked form, pivot norms recomputed at every step rather
// than downdated). Pivots |R_kk| ≤ tolerance × |R_00| are dropped, which
// leaves X ≈ P W Q₁ᵀ with W = R₁ᵀ (m × r, full column rank) and Q₁ the first
// r columns of Q. Then X⁺ = Q₁ W⁺ Pᵀ exactly (a full-column-rank times a
// full-row-rank factor), and W⁺ c is the least-squares solution of an m × r
// system, which a second, tiny Householder QR gives. The pivots of a
// column-pivoted QR bracket the singular values within factors that depend on
// the size only, so the cut is rank-revealing in practice, and for the 3 × 7
// or 3 × 17 Jacobians of position tasks it costs a few hundred flops.
//
// Columns of X that are zero are left out before the decomposition: a
// point's Jacobian is zero in the joints outside its chain (an iCub hand
// depends on 10 of the 17: torso and one arm) and in a joint whose axis
// passes through the point (the LWR elbow point lies on joint 3's axis; that
// column comes out of the kinematics as rounding, about 1e-17, and counts as
// zero when all its entries are within 4 ε of the largest |X_ij|). Their y is
// zero in the minimum-norm solution. With fewer kept columns than rows (the
// LWR elbow: 2 joints for 3 rows) and full column rank, y = (Xᵀ X)⁻¹ Xᵀ b
// by the 1 × 1 or 2 × 2 normal equations, under the same κ² ≤ 10⁶ bound.
//
// The loops are written out over contiguous columns instead of going through
// Eigen's ColPivHouseholderQR: for systems this small the generic
// decomposition spends most of its time outside the arithmetic. Measured
// with callgrind on the iCub E2 step (docs/BENCHMARKS.md, "Speed"): Eigen's
// decomposition took about 5 300 instructions per 3 × 17 solve, the QR here
// about 3 000 on a hand's 3 × 10 nonzero block, the normal equations about
// 700. tests/control/pseudo_inverse_test.cpp checks both paths against the
// Moore–Penrose conditions from an SVD and against Eigen's complete
// orthogonal decomposition.
//
// All buffers are sized in the constructor: solve() never allocates.
#pragma once

#include <Eigen/Core>

#include <limits>
#include <vector>

namespace safeprio::control {

class PseudoInverseSolver {
 public:
  /// For m × n systems; `relative_tolerance` in (0, 1) is the pivot cut-off
  /// relative to the largest pivot. Throws std::invalid_argument otherwise.
  PseudoInverseSolver(int rows, int cols, double relative_tolerance);

  /// y = X⁺ b (X: rows × cols, b: rows, y: cols). Returns the numerical rank.
  /// A non-finite X gives a y of NaNs (and rank 0), never a silent zero.
  int solve(const Eigen::Ref<const Eigen::MatrixXd>& X, const Eigen::VectorXd& b, Eigen::Ref<Eigen::VectorXd> y);

  int rows() const { return rows_; }
  int cols() const { return cols_; }

  /// The normal-equations path's limits: at most this many rows, and the
  /// bound on κ(X)² below which it is taken.
  static constexpr int kMostNormalEquationRows = 6;
  static constexpr double kMostNormalEquationConditionSquared = 1e6;
  /// Columns whose entries are all within this fraction of the largest |X_ij|
  /// count as zero (rounding of an exact zero), when the tolerance allows it.
  static constexpr double kNegligibleColumn = 4.0 * std::numeric_limits<double>::epsilon();

 private:
  int rows_, cols_;
  double tolerance_;
  Eigen::MatrixXd a_;      ///< Xᵀ (cols × rows), overwritten by R and the reflectors
  Eigen::VectorXd tau_;    ///< the reflectors' coefficients
  std::vector<int> perm_;  ///< column k of Xᵀ P is column perm_[k] of Xᵀ
  std::vector<int> kept_;  ///< the columns of X that are not exactly zero
  Eigen::VectorXd c_;      ///< Pᵀ b, then W⁺ c in its head
  Eigen::MatrixXd w_;      ///< W, rows × rank (left columns used)
  Eigen::VectorXd z_;      ///< Qᵀ y, cols
};

}  // namespace safeprio::control
