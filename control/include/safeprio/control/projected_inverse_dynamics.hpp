// Torques of a floating-base robot whose feet are held by contact
// constraints: projected inverse dynamics (Aghili 2005; Mistry, Buchli,
// Schaal, ICRA 2010), docs/ENGINE.md "Floating base: the contact-consistent
// torque". With ν = (v_b, ω_b, q̇) ∈ R^(6+n), the dynamics
//   M ν̇ + h = Sᵀ τ + J_cᵀ λ,  S = [0_(n×6) I_n],
// and k contact rows J_c ν̇ + J̇_c ν = 0 (J_c of full row rank k ≤ 6 + n):
//   P  = I − J_c⁺ J_c                   (projector onto J_c's null space)
//   ν̇_c = −J_c⁺ J̇_c ν                   (least acceleration keeping the contacts)
//   τ  = (P Sᵀ)⁺ P (M ν̇* + h)           (least squares, minimum norm)
// for a desired ν̇* (tasks blended inside N_c, or ν̇_c alone). The least-
// squares, minimum-norm solution is τ = (Aᵀ A)⁺ Aᵀ P b with A = P Sᵀ, and
// Aᵀ A = S P Sᵀ = P_jj (the joint block of P), Aᵀ P = S P: τ = P_jj⁺ (P b)_j.
// P_jj has rank 6 + n − k at most (two flat feet: 23 of 29), not n: the
// six internal wrenches the feet can exert on each other take no motion,
// and the minimum norm leaves them out. The eigenvalues of P_jj lie in
// [0, 1]; those ≤ 1e-9 count as zero.
// The contact wrench is not imposed; λ = (J_cᵀ)⁺ (M ν̇* + h − Sᵀ τ) is what the
// contacts must supply, returned for checks.
//
// Sized once; compute() does not allocate.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

namespace safeprio::control {

class ProjectedInverseDynamics {
 public:
  /// n joints, k contact rows.
  ProjectedInverseDynamics(int joints, int contact_rows);

  int joints() const { return n_; }
  int contact_rows() const { return k_; }

  /// ν̇_c = −J_c⁺ J̇_c ν from J_c (k × (6+n)) and J̇_c ν (k); also prepares P.
  /// Returns false when J_c J_cᵀ is not positive definite (rank-deficient contacts).
  bool set_contacts(const Eigen::MatrixXd& contact_jacobian, const Eigen::VectorXd& contact_jdot_nu);
  /// ν̇_c of the last set_contacts.
  const Eigen::VectorXd& constraint_acceleration() const { return nu_dot_c_; }
  /// The projector P = I − J_c⁺ J_c of the last set_contacts.
  const Eigen::MatrixXd& projector() const { return projector_; }

  /// τ = (P Sᵀ)⁺ P (M ν̇* + h) into `tau` (dim n); false when the projected
  /// dynamics cannot be met by joint torques (the contacts do not hold the
  /// base: a residual P (b − Sᵀ τ) above 1e-9 ‖b‖).
  bool torques(const Eigen::MatrixXd& mass, const Eigen::VectorXd& bias, const Eigen::VectorXd& nu_dot_star,
               Eigen::VectorXd& tau);
  /// λ = (J_cᵀ)⁺ (M ν̇* + h − Sᵀ τ) of the last torques().
  const Eigen::VectorXd& contact_wrench() const { return lambda_; }

 private:
  int n_, k_;
  Eigen::MatrixXd jc_, gram_, projector_, jc_pinv_t_, pjj_;
  Eigen::LLT<Eigen::MatrixXd> gram_llt_;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> pjj_eigen_;
  Eigen::VectorXd nu_dot_c_, rhs_, projected_, joint_rhs_, residual_, lambda_, small_;
};

}  // namespace safeprio::control
