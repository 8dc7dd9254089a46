// Minimum-norm solution y = X⁺ b of a small system, as the λ = 0 branch of
// the UF torque needs it every control step (docs/PAPER.md §1.3, §5.5: the elbow
// Jacobian always has rank 2, so X⁺ must be a true, rank-revealing
// pseudo-inverse; Jᵀ(J Jᵀ)⁻¹ blows up).
//
// Method: column-pivoted Householder QR of Xᵀ (n × m), Xᵀ P = Q R. Pivots
// |R_kk| ≤ tolerance × |R_00| are dropped, which leaves X ≈ P W Q₁ᵀ with
// W = R₁ᵀ (m × r, full column rank) and Q₁ the first r columns of Q. Then
// X⁺ = Q₁ W⁺ Pᵀ exactly (a full-column-rank times a full-row-rank factor),
// and W⁺ c is the least-squares solution of an m × r system, which a second,
// tiny Householder QR gives. For the 3 × 7 Jacobians of a position task this
// is about four times cheaper than a Jacobi SVD and just as rank-revealing
// in practice (the pivots of a column-pivoted QR bracket the singular values
// within factors that depend on the size only).
//
// All buffers are sized in the constructor: solve() never allocates.
#pragma once

#include <Eigen/Core>
#include <Eigen/QR>

namespace safeprio::control {

class PseudoInverseSolver {
 public:
  /// For m × n systems; `relative_tolerance` in (0, 1) is the pivot cut-off
  /// relative to the largest pivot. Throws std::invalid_argument otherwise.
  PseudoInverseSolver(int rows, int cols, double relative_tolerance);

  /// y = X⁺ b (X: rows × cols, b: rows, y: cols). Returns the numerical rank.
  int solve(const Eigen::Ref<const Eigen::MatrixXd>& X, const Eigen::VectorXd& b, Eigen::Ref<Eigen::VectorXd> y);

  int rows() const { return rows_; }
  int cols() const { return cols_; }

 private:
  int rows_, cols_;
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr_;
  Eigen::VectorXd c_;                        ///< Pᵀ b, rows
  Eigen::MatrixXd w_;                        ///< W, rows × rank (left columns used)
  Eigen::VectorXd w_tau_;                    ///< Householder coefficients of W's QR
  Eigen::VectorXd z_;                        ///< Qᵀ y, cols
};

}  // namespace safeprio::control
