#include "safeprio/control/pseudo_inverse.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace safeprio::control {
namespace {

// The Householder reflector H = I − τ v vᵀ with v = [1; x[1..len)] that maps
// x[0..len) to [β; 0]: x[1..len) is overwritten by v's tail, x[0] by β
// (LAPACK's xLARFG). τ = 0 (H = I) when the tail is already zero.
inline double make_reflector(double* x, int len) {
  const double alpha = x[0];
  double sigma = 0.0;
  for (int i = 1; i < len; ++i) sigma += x[i] * x[i];
  if (sigma == 0.0) return 0.0;
  const double beta = -std::copysign(std::sqrt(alpha * alpha + sigma), alpha);
  const double scale = 1.0 / (alpha - beta);
  for (int i = 1; i < len; ++i) x[i] *= scale;
  x[0] = beta;
  return (beta - alpha) / beta;
}

// y[0..len) ← H y with H = I − τ v vᵀ, v = [1; v[1..len)].
inline void apply_reflector(const double* v, double tau, double* y, int len) {
  if (tau == 0.0) return;
  double dot = y[0];
  for (int i = 1; i < len; ++i) dot += v[i] * y[i];
  dot *= tau;
  y[0] -= dot;
  for (int i = 1; i < len; ++i) y[i] -= dot * v[i];
}

// The columns of X (m × cols, column major, column i at x + i × stride)
// that are not exactly zero, into `kept`; returns their count. M > 0 fixes m
// at compile time, so the inner loops unroll for the common 3-row tasks.
template <int M>
int nonzero_columns(const double* x, Eigen::Index stride, int m_dynamic, int cols, int* kept) {
  const int m = M > 0 ? M : m_dynamic;
  int n = 0;
  for (int i = 0; i < cols; ++i) {
    const double* column = x + i * stride;
    bool zero = true;
    for (int j = 0; j < m; ++j) zero = zero && column[j] == 0.0;
    if (!zero) kept[n++] = i;
  }
  return n;
}

// y = Xᵀ (X Xᵀ)⁻¹ b over the n kept columns (y zero elsewhere) when the
// L D Lᵀ factors of X Xᵀ exist with D > 0 and the bound on κ(X)² is at most
// `most_condition_squared`; false, y untouched, otherwise. m ≤ kMostRows.
constexpr int kMostRows = PseudoInverseSolver::kMostNormalEquationRows;
template <int M>
bool normal_equations(const double* x, Eigen::Index stride, int m_dynamic, const int* kept, int n, const double* b,
                      double most_condition_squared, Eigen::Ref<Eigen::VectorXd> y) {
  const int m = M > 0 ? M : m_dynamic;
  // G = X Xᵀ over the kept columns, lower triangle, in one pass over X.
  double g[kMostRows][kMostRows] = {};
  for (int i = 0; i < n; ++i) {
    const double* column = x + kept[i] * stride;
    for (int j = 0; j < m; ++j)
      for (int l = 0; l <= j; ++l) g[j][l] += column[j] * column[l];
  }
  double trace = 0.0;
  for (int j = 0; j < m; ++j) trace += g[j][j];
  // G = L D Lᵀ in place (L unit lower triangular, no square roots), det G =
  // Π D_jj; one division per row, the rest multiplications by 1 / D_jj.
  double det = 1.0, inv_d[kMostRows];
  for (int j = 0; j < m; ++j) {
    double d = g[j][j];
    for (int k = 0; k < j; ++k) d -= g[j][k] * g[j][k] * g[k][k];
    if (!(d > 0.0) || !std::isfinite(d)) return false;  // singular, indefinite by rounding, or NaN
    det *= d;
    g[j][j] = d;
    inv_d[j] = 1.0 / d;
    for (int i = j + 1; i < m; ++i) {
      double s = g[i][j];
      for (int k = 0; k < j; ++k) s -= g[i][k] * g[j][k] * g[k][k];
      g[i][j] = s * inv_d[j];
    }
  }
  // κ(X)² = λ_max / λ_min of G with λ_max ≤ tr G and, by the AM–GM
  // inequality on the other m − 1 eigenvalues, λ_min ≥ det G / (tr G / (m − 1))^(m − 1).
  if (m > 1) {
    double bound = trace;
    for (int k = 1; k < m; ++k) bound *= trace / (m - 1);
    if (!(bound <= most_condition_squared * det)) return false;
  }
  // c = G⁻¹ b = L⁻ᵀ D⁻¹ L⁻¹ b, then y = Xᵀ c on the kept columns.
  double c[kMostRows];
  for (int j = 0; j < m; ++j) {
    double s = b[j];
    for (int k = 0; k < j; ++k) s -= g[j][k] * c[k];
    c[j] = s;
  }
  for (int j = m - 1; j >= 0; --j) {
    double s = c[j] * inv_d[j];
    for (int k = j + 1; k < m; ++k) s -= g[k][j] * c[k];
    c[j] = s;
  }
  y.setZero();
  for (int i = 0; i < n; ++i) {
    const double* column = x + kept[i] * stride;
    double s = 0.0;
    for (int j = 0; j < m; ++j) s += column[j] * c[j];
    y(kept[i]) = s;
  }
  return true;
}

// The same for m = 3 by the adjugate: G⁻¹ = adj(G) / det G, whose six
// cofactors are independent 2 × 2 determinants, so the solve is one division
// deep instead of three. det G > 0 and the κ bound above make G safely
// positive definite (a Gram matrix is positive semidefinite; rounding moves
// its eigenvalues by about ε tr G, far below the λ_min the bound implies).
bool normal_equations_3(const double* x, Eigen::Index stride, const int* kept, int n, const double* b,
                        double most_condition_squared, Eigen::Ref<Eigen::VectorXd> y) {
  double g00 = 0.0, g01 = 0.0, g02 = 0.0, g11 = 0.0, g12 = 0.0, g22 = 0.0;
  for (int i = 0; i < n; ++i) {
    const double* column = x + kept[i] * stride;
    const double x0 = column[0], x1 = column[1], x2 = column[2];
    g00 += x0 * x0;
    g01 += x1 * x0;
    g02 += x2 * x0;
    g11 += x1 * x1;
    g12 += x2 * x1;
    g22 += x2 * x2;
  }
  const double c00 = g11 * g22 - g12 * g12, c01 = g02 * g12 - g01 * g22, c02 = g01 * g12 - g02 * g11;
  const double c11 = g00 * g22 - g02 * g02, c12 = g01 * g02 - g00 * g12, c22 = g00 * g11 - g01 * g01;
  const double det = g00 * c00 + g01 * c01 + g02 * c02;
  const double trace = g00 + g11 + g22;
  if (!(det > 0.0) || !std::isfinite(det)) return false;  // singular, indefinite by rounding, or NaN
  if (!(trace * (trace / 2) * (trace / 2) <= most_condition_squared * det)) return false;
  const double inv_det = 1.0 / det;
  const double c0 = (c00 * b[0] + c01 * b[1] + c02 * b[2]) * inv_det;
  const double c1 = (c01 * b[0] + c11 * b[1] + c12 * b[2]) * inv_det;
  const double c2 = (c02 * b[0] + c12 * b[1] + c22 * b[2]) * inv_det;
  y.setZero();
  for (int i = 0; i < n; ++i) {
    const double* column = x + kept[i] * stride;
    y(kept[i]) = column[0] * c0 + column[1] * c1 + column[2] * c2;
  }
  return true;
}

// The minimum-norm least-squares y = X⁺ b by a column-pivoted Householder QR
// of Xᵀ over the n kept columns, with the rank decided by the relative
// tolerance on the pivots; returns the rank. M > 0 fixes m at compile time
// (the same operations in the same order, unrolled). Scratch: a (n × m),
// taus (m), perm (m), c (m), w (m × m), z (n).
template <int M>
int rank_revealing_solve(const double* x, Eigen::Index stride, int m_dynamic, const int* kept, int n, const double* b,
                         double tolerance, double* a, double* taus, int* perm, double* c, double* w, double* z,
                         Eigen::Ref<Eigen::VectorXd> y) {
  const int m = M > 0 ? M : m_dynamic;
  // column j of A = Xᵀ is row j of X (kept columns), n × m
  for (int i = 0; i < n; ++i) {
    const double* column = x + kept[i] * stride;
    for (int j = 0; j < m; ++j) a[j * n + i] = column[j];
  }
  for (int j = 0; j < m; ++j) perm[j] = j;

  // Xᵀ P = Q R, one reflector per accepted pivot.
  int rank = 0;
  double largest_pivot = 0.0;
  const int steps = std::min(m, n);
  for (int k = 0; k < steps; ++k) {
    int pivot = k;
    double pivot_sq = -1.0;
    for (int j = k; j < m; ++j) {
      const double* column = a + j * n;
      double sq = 0.0;
      for (int i = k; i < n; ++i) sq += column[i] * column[i];
      if (!std::isfinite(sq)) {  // NaN or overflow in X: no meaningful X⁺
        y.setConstant(std::numeric_limits<double>::quiet_NaN());
        return 0;
      }
      if (sq > pivot_sq) {
        pivot_sq = sq;
        pivot = j;
      }
    }
    const double pivot_norm = std::sqrt(pivot_sq);
    if (k == 0) largest_pivot = pivot_norm;
    if (!(pivot_norm > tolerance * largest_pivot)) break;  // also X = 0: rank 0
    if (pivot != k) {
      std::swap_ranges(a + k * n, a + (k + 1) * n, a + pivot * n);
      std::swap(perm[k], perm[pivot]);
    }
    double* column = a + k * n;
    taus[k] = make_reflector(column + k, n - k);
    for (int j = k + 1; j < m; ++j) apply_reflector(column + k, taus[k], a + j * n + k, n - k);
    rank = k + 1;
  }
  if (rank == 0) {
    y.setZero();
    return 0;
  }

  // X y = b reads W (Q₁ᵀ y) = Pᵀ b with W = R₁ᵀ, W(j, k) = R(k, j) = a[j n + k].
  for (int j = 0; j < m; ++j) c[j] = b[perm[j]];
  const int r = rank;
  if (r == m) {
    // Full row rank: W is square and lower triangular, the system exact.
    for (int j = 0; j < m; ++j) {
      double s = c[j];
      for (int k = 0; k < j; ++k) s -= a[j * n + k] * c[k];
      c[j] = s / a[j * n + j];
    }
  } else {
    // W (m × r) has more rows than columns: least squares by Householder QR
    // of W in place, then the r × r upper-triangular solve.
    for (int k = 0; k < r; ++k)
      for (int j = 0; j < m; ++j) w[k * m + j] = j >= k ? a[j * n + k] : 0.0;
    for (int k = 0; k < r; ++k) {
      double* column = w + k * m + k;
      const double tau = make_reflector(column, m - k);
      for (int j = k + 1; j < r; ++j) apply_reflector(column, tau, w + j * m + k, m - k);
      apply_reflector(column, tau, c + k, m - k);
    }
    for (int k = r - 1; k >= 0; --k) {
      double s = c[k];
      for (int j = k + 1; j < r; ++j) s -= w[j * m + k] * c[j];
      c[k] = s / w[k * m + k];
    }
  }
  // y = Q₁ c = H₀ H₁ … H_{r−1} [c; 0], scattered to the kept columns.
  for (int i = 0; i < n; ++i) z[i] = i < r ? c[i] : 0.0;
  for (int k = r - 1; k >= 0; --k) apply_reflector(a + k * n + k, taus[k], z + k, n - k);
  y.setZero();
  for (int i = 0; i < n; ++i) y(kept[i]) = z[i];
  return r;
}

}  // namespace

PseudoInverseSolver::PseudoInverseSolver(int rows, int cols, double relative_tolerance)
    : rows_(rows), cols_(cols), tolerance_(relative_tolerance) {
  if (rows < 1 || cols < 1)
    throw std::invalid_argument("pseudo-inverse: the system must be at least 1 x 1, got " + std::to_string(rows) +
                                " x " + std::to_string(cols));
  if (!(relative_tolerance > 0.0) || !(relative_tolerance < 1.0))
    throw std::invalid_argument("pseudo-inverse: tolerance must be in (0, 1), got " + std::to_string(relative_tolerance));
  a_.resize(cols, rows);
  tau_.resize(std::min(rows, cols));
  perm_.resize(static_cast<std::size_t>(rows));
  kept_.resize(static_cast<std::size_t>(cols));
  c_.resize(rows);
  w_.resize(rows, std::min(rows, cols));
  z_.resize(cols);
}

int PseudoInverseSolver::solve(const Eigen::Ref<const Eigen::MatrixXd>& X, const Eigen::VectorXd& b,
                               Eigen::Ref<Eigen::VectorXd> y) {
  eigen_assert(X.rows() == rows_ && X.cols() == cols_ && b.size() == rows_ && y.size() == cols_);
  // Columns of X that are exactly zero (the joints a Jacobian's point does
  // not depend on) get y = 0 in the minimum-norm solution and add exact zeros
  // to every sum below: the system is solved on the others only. X is column
  // major, so column i is the m doubles at x + i × stride.
  const int m = rows_;
  const double* x = X.data();
  const Eigen::Index stride = X.outerStride();
  int* kept = kept_.data();
  const int n = m == 3 ? nonzero_columns<3>(x, stride, m, cols_, kept) : nonzero_columns<0>(x, stride, m, cols_, kept);
  if (m <= kMostNormalEquationRows && n >= m) {
    const double c2 = kMostNormalEquationConditionSquared;
    if (m == 3 ? normal_equations_3(x, stride, kept, n, b.data(), c2, y)
               : normal_equations<0>(x, stride, m, kept, n, b.data(), c2, y))
      return m;
  }

  return m == 3 ? rank_revealing_solve<3>(x, stride, m, kept, n, b.data(), tolerance_, a_.data(), tau_.data(),
                                           perm_.data(), c_.data(), w_.data(), z_.data(), y)
                 : rank_revealing_solve<0>(x, stride, m, kept, n, b.data(), tolerance_, a_.data(), tau_.data(),
                                           perm_.data(), c_.data(), w_.data(), z_.data(), y);
}

}  // namespace safeprio::control
