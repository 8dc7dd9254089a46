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
      pjj_(joints, joints),
      gram_llt_(contact_rows),
      pjj_eigen_(joints),
      nu_dot_c_(6 + joints),
      rhs_(6 + joints),
      projected_(6 + joints),
      joint_rhs_(joints),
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
  small_ = contact_jdot_nu;
  nu_dot_c_.noalias() = -(jc_pinv_t_.transpose() * small_);
  return true;
}

bool ProjectedInverseDynamics::torques(const Eigen::MatrixXd& mass, const Eigen::VectorXd& bias,
                                       const Eigen::VectorXd& nu_dot_star, Eigen::VectorXd& tau) {
  if (mass.rows() != 6 + n_ || mass.cols() != 6 + n_ || bias.size() != 6 + n_ || nu_dot_star.size() != 6 + n_ ||
      tau.size() != n_)
    throw std::invalid_argument("ProjectedInverseDynamics::torques: sizes must be 6 + n (tau: n)");
  rhs_ = bias;
  rhs_.noalias() += mass * nu_dot_star;
  projected_.noalias() = projector_ * rhs_;
  // τ = P_jj⁺ (P b)_j, the pseudo-inverse by P_jj's eigendecomposition.
  pjj_ = projector_.bottomRightCorner(n_, n_);
  pjj_eigen_.compute(pjj_);
  if (pjj_eigen_.info() != Eigen::Success) return false;
  joint_rhs_.noalias() = pjj_eigen_.eigenvectors().transpose() * projected_.tail(n_);
  for (int i = 0; i < n_; ++i) {
    const double e = pjj_eigen_.eigenvalues()[i];
    joint_rhs_[i] = e > 1e-9 ? joint_rhs_[i] / e : 0.0;
  }
  tau.noalias() = pjj_eigen_.eigenvectors() * joint_rhs_;
  residual_ = rhs_;
  residual_.tail(n_) -= tau;
  lambda_.noalias() = jc_pinv_t_ * residual_;
  projected_.noalias() = projector_ * residual_;  // what the torques leave unmet
  return projected_.norm() <= 1e-9 * (1.0 + rhs_.norm());
}

}  // namespace safeprio::control
