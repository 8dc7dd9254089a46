#include "safeprio/control/pseudo_inverse.hpp"

#include <Eigen/Householder>

#include <algorithm>
#include <stdexcept>
#include <string>

namespace safeprio::control {

PseudoInverseSolver::PseudoInverseSolver(int rows, int cols, double relative_tolerance)
    : rows_(rows),
      cols_(cols),
      qr_(cols > 0 ? cols : 1, rows > 0 ? rows : 1),
      c_(rows > 0 ? rows : 1),
      w_(rows > 0 ? rows : 1, std::max(1, std::min(rows, cols))),
      w_tau_(std::max(1, std::min(rows, cols))),
      z_(cols > 0 ? cols : 1) {
  if (rows < 1 || cols < 1)
    throw std::invalid_argument("pseudo-inverse: the system must be at least 1 x 1, got " + std::to_string(rows) +
                                " x " + std::to_string(cols));
  if (!(relative_tolerance > 0.0) || !(relative_tolerance < 1.0))
    throw std::invalid_argument("pseudo-inverse: tolerance must be in (0, 1), got " + std::to_string(relative_tolerance));
  qr_.setThreshold(relative_tolerance);
}

int PseudoInverseSolver::solve(const Eigen::Ref<const Eigen::MatrixXd>& X, const Eigen::VectorXd& b,
                               Eigen::Ref<Eigen::VectorXd> y) {
  eigen_assert(X.rows() == rows_ && X.cols() == cols_ && b.size() == rows_ && y.size() == cols_);
  qr_.compute(X.transpose());  // copies Xᵀ into the decomposition's own storage
  const int r = static_cast<int>(qr_.rank());
  if (r == 0) {
    y.setZero();
    return 0;
  }
  // Xᵀ P = Q R, so X y = b reads Rᵀ (Qᵀ y) = Pᵀ b; column k of P is e_{indices(k)}.
  const auto& indices = qr_.colsPermutation().indices();
  for (int k = 0; k < rows_; ++k) c_(k) = b(indices(k));
  const Eigen::MatrixXd& qr = qr_.matrixQR();
  auto W = w_.leftCols(r);
  for (int k = 0; k < r; ++k)
    for (int i = 0; i < rows_; ++i) W(i, k) = i >= k ? qr(k, i) : 0.0;

  if (r == rows_) {
    // Full row rank: W is square and lower triangular, the system exact.
    W.triangularView<Eigen::Lower>().solveInPlace(c_);
  } else {
    // W (rows × r) has more rows than columns: least squares by Householder
    // QR in place. The workspace is one scalar per column being updated.
    double workspace = 0.0;
    for (int k = 0; k < r; ++k) {
      const int remaining = rows_ - k;
      double beta = 0.0;
      W.col(k).tail(remaining).makeHouseholderInPlace(w_tau_(k), beta);
      W(k, k) = beta;
      const auto essential = W.col(k).tail(remaining - 1);
      for (int j = k + 1; j < r; ++j)
        W.col(j).tail(remaining).applyHouseholderOnTheLeft(essential, w_tau_(k), &workspace);
      c_.tail(remaining).applyHouseholderOnTheLeft(essential, w_tau_(k), &workspace);
    }
    W.topRows(r).triangularView<Eigen::Upper>().solveInPlace(c_.head(r));
  }
  // y = Q [w; 0] = H_0 H_1 … H_{p-1} [w; 0], applied reflector by reflector on
  // column segments (HouseholderSequence on a Ref destination allocates).
  z_.setZero();
  z_.head(r) = c_.head(r);
  const Eigen::VectorXd& h = qr_.hCoeffs();
  double workspace = 0.0;
  for (Eigen::Index k = h.size() - 1; k >= 0; --k) {
    const Eigen::Index remaining = cols_ - k;
    z_.tail(remaining).applyHouseholderOnTheLeft(qr.col(k).tail(remaining - 1), h(k), &workspace);
  }
  y = z_;
  return r;
}

}  // namespace safeprio::control
