#include "safeprio/control/unified_framework.hpp"

#include <cmath>
#include <stdexcept>

namespace safeprio::control {

Metric parse_metric(const std::string& name) {
  if (name == "authors") return Metric::kAuthors;
  if (name == "inertia") return Metric::kInertia;
  if (name == "identity") return Metric::kIdentity;
  throw std::invalid_argument("unknown metric '" + name + "' (expected authors, inertia or identity)");
}

const char* metric_name(Metric metric) {
  switch (metric) {
    case Metric::kAuthors: return "authors";
    case Metric::kInertia: return "inertia";
    case Metric::kIdentity: return "identity";
  }
  return "?";
}

namespace {

const TaskTorqueSettings& validated(const TaskTorqueSettings& settings) {
  if (!(settings.lambda >= 0.0) || !std::isfinite(settings.lambda))
    throw std::invalid_argument("lambda must be finite and >= 0, got " + std::to_string(settings.lambda));
  if (!(settings.pinv_tolerance > 0.0) || settings.pinv_tolerance >= 1.0)
    throw std::invalid_argument("pinv_tolerance must be in (0, 1), got " + std::to_string(settings.pinv_tolerance));
  return settings;
}

}  // namespace

UnifiedFrameworkSolver::UnifiedFrameworkSolver(int task_dim, int dof, const TaskTorqueSettings& settings)
    : settings_(validated(settings)),
      x_(task_dim, dof),
      xt_(dof, task_dim),
      y_(dof),
      tmp_m_(task_dim),
      gram_(task_dim, task_dim),
      gram_llt_(task_dim),
      pinv_(task_dim, dof, settings.pinv_tolerance) {}

void UnifiedFrameworkSolver::solve(const Eigen::MatrixXd& mass_matrix, const InertiaFactor& factor,
                                   const Eigen::MatrixXd& A, const Eigen::VectorXd& b, bool a_is_identity,
                                   Eigen::Ref<Eigen::VectorXd> u) {
  switch (settings_.metric) {
    case Metric::kAuthors:
      solve_acceleration(A, b, a_is_identity, y_);
      u.noalias() = mass_matrix * y_;
      return;
    case Metric::kInertia:
      // X = A L⁻ᵀ, i.e. Xᵀ = L⁻¹ Aᵀ; u = L y.
      xt_ = A.transpose();
      factor.llt.matrixL().solveInPlace(xt_);
      x_ = xt_.transpose();
      solve_y(b);
      u.noalias() = factor.llt.matrixL() * y_;
      return;
    case Metric::kIdentity:
      // X = A M⁻¹, i.e. Xᵀ = M⁻¹ Aᵀ; u = y.
      xt_ = A.transpose();
      factor.llt.solveInPlace(xt_);
      x_ = xt_.transpose();
      solve_y(b);
      u = y_;
      return;
  }
}

void UnifiedFrameworkSolver::solve_acceleration(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::VectorXd& b,
                                                bool a_is_identity, Eigen::Ref<Eigen::VectorXd> y) {
  eigen_assert(settings_.metric == Metric::kAuthors);
  // X = A. For A = I and λ = 0, y = b exactly.
  if (a_is_identity && settings_.lambda == 0.0) {
    y = b;
    last_rank_ = static_cast<int>(b.size());
    return;
  }
  if (settings_.lambda == 0.0) {  // y = A⁺ b straight into y (no copies of A)
    last_rank_ = pinv_.solve(A, b, y);
    return;
  }
  x_ = A;
  solve_y(b);
  y = y_;
}

void UnifiedFrameworkSolver::solve_y(const Eigen::VectorXd& b) {
  if (settings_.lambda > 0.0) {
    gram_.noalias() = x_ * x_.transpose();
    gram_.diagonal().array() += settings_.lambda;
    gram_llt_.compute(gram_);
    tmp_m_ = b;
    gram_llt_.solveInPlace(tmp_m_);
    y_.noalias() = x_.transpose() * tmp_m_;
    return;
  }
  last_rank_ = pinv_.solve(x_, b, y_);
}

}  // namespace safeprio::control
