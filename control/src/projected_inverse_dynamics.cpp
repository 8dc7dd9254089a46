#include "safeprio/control/projected_inverse_dynamics.hpp"

#include <stdexcept>

namespace safeprio::control {

ProjectedInverseDynamics::ProjectedInverseDynamics(int joints, int contact_rows)
    : n_(joints),
      k_(contact_rows),
      jc_(contact_rows, 6 + joints),
      gram_(contact_rows, contact_rows),
      projector_(6 + joints, 6 + joints),
      jc_pinv_t_(contact_rows, 6 + joints),
      kkt_(contact_rows + 6, contact_rows + 6),
      gram_llt_(contact_rows),
      kkt_rank_(contact_rows + 6, contact_rows + 6),
      kkt_lu_(contact_rows + 6),
      nu_dot_c_(6 + joints),
      rhs_(6 + joints),
      projected_(6 + joints),
      kkt_rhs_(contact_rows + 6),
      kkt_solution_(contact_rows + 6),
      residual_(6 + joints),
      lambda_(contact_rows),
      small_(contact_rows) {
  if (joints < 0 || contact_rows < 0 || contact_rows > 6 + joints)
    throw std::invalid_argument("ProjectedInverseDynamics: expected 0 <= contact rows <= 6 + joints");
}

bool ProjectedInverseDynamics::set_contacts(const Eigen::MatrixXd& contact_jacobian,
                                            const Eigen::VectorXd& contact_jdot_nu) {
  if (contact_jacobian.rows() != k_ || contact_jacobian.cols() != 6 + n_ || contact_jdot_nu.size() != k_)
    throw std::invalid_argument("ProjectedInverseDynamics::set_contacts: J_c must be k x (6+n), J̇_c ν dim k");
  jc_ = contact_jacobian;
  gram_.noalias() = jc_ * jc_.transpose();
  gram_llt_.compute(gram_);
  if (gram_llt_.info() != Eigen::Success) return false;
  // (J_c⁺)ᵀ = (J_c J_cᵀ)⁻¹ J_c (full row rank).
  jc_pinv_t_ = jc_;
  gram_llt_.solveInPlace(jc_pinv_t_);
  projector_.setIdentity();
  projector_.noalias() -= jc_pinv_t_.transpose() * jc_;
  small_ = -contact_jdot_nu;
  nu_dot_c_.noalias() = jc_pinv_t_.transpose() * small_;
  // The torques' KKT matrix depends on J_c only: factor it here.
  const auto base = jc_.leftCols<6>();
  const auto joints = jc_.rightCols(n_);
  kkt_.setZero();
  kkt_.topLeftCorner(k_, k_).noalias() = joints * joints.transpose();
  kkt_.topRightCorner(k_, 6) = base;
  kkt_.bottomLeftCorner(6, k_) = base.transpose();
  kkt_rank_.compute(kkt_);
  kkt_invertible_ = kkt_rank_.isInvertible();
  if (kkt_invertible_) kkt_lu_.compute(kkt_);
  return true;
}

bool ProjectedInverseDynamics::torques(const Eigen::MatrixXd& mass, const Eigen::VectorXd& bias,
                                       const Eigen::VectorXd& nu_dot_star, Eigen::VectorXd& tau) {
  if (mass.rows() != 6 + n_ || mass.cols() != 6 + n_ || bias.size() != 6 + n_ || nu_dot_star.size() != 6 + n_ ||
      tau.size() != n_)
    throw std::invalid_argument("ProjectedInverseDynamics::torques: sizes must be 6 + n (tau: n)");
  rhs_ = bias;
  rhs_.noalias() += mass * nu_dot_star;
  if (!kkt_invertible_) return false;
  // min ‖b_j − J_jᵀ λ‖² subject to J_bᵀ λ = b_b (header): τ = b_j − J_jᵀ λ.
  kkt_rhs_.head(k_).noalias() = jc_.rightCols(n_) * rhs_.tail(n_);
  kkt_rhs_.tail<6>() = rhs_.head<6>();
  kkt_solution_ = kkt_lu_.solve(kkt_rhs_);
  lambda_ = kkt_solution_.head(k_);
  tau = rhs_.tail(n_);
  tau.noalias() -= jc_.rightCols(n_).transpose() * lambda_;
  residual_ = rhs_;
  residual_.tail(n_) -= tau;
  projected_.noalias() = projector_ * residual_;  // what the torques leave unmet
  return projected_.norm() <= 1e-9 * (1.0 + rhs_.norm());
}

}  // namespace safeprio::control
