// Torques of a floating-base robot whose feet are held by contact
// constraints: projected inverse dynamics (Aghili 2005; Mistry, Buchli,
// Schaal, ICRA 2010), docs/ENGINE.md "Floating base: the contact-consistent
// torque". With ν = (v_b, ω_b, q̇) ∈ R^(6+n), the dynamics
//   M ν̇ + h = Sᵀ τ + J_cᵀ λ,  S = [0_(n×6) I_n],
// and k contact rows J_c ν̇ + J̇_c ν = 0 (J_c of full row rank k ≤ 6 + n):
//   P  = I − J_c⁺ J_c                   (projector onto J_c's null space)
//   ν̇_c = −J_c⁺ J̇_c ν                   (least acceleration keeping the contacts)
//   τ  = (P Sᵀ)⁺ P (M ν̇* + h)           (least squares, minimum norm)
// for a desired ν̇* (tasks blended inside N_c, or ν̇_c alone). The set of
// torques meeting the projected dynamics P (Sᵀ τ − b) = 0, b = M ν̇* + h, is
// {τ : Sᵀ τ = b − J_cᵀ λ for some λ}: with J_c = [J_b J_j] (base and joint
// columns) the base rows J_bᵀ λ = b_b and τ = b_j − J_jᵀ λ. The minimum-norm
// τ (the value of (P Sᵀ)⁺ P b) minimizes ‖b_j − J_jᵀ λ‖² subject to
// J_bᵀ λ = b_b, a (k+6)-square KKT system
//   [J_j J_jᵀ  J_b] [λ]   [J_j b_j]
//   [J_bᵀ      0  ] [μ] = [b_b    ],
// nonsingular when J_b has rank 6 (a flat foot holds the base) because J_c
// has full row rank; its λ is the contact wrench the torques leave to the
// contacts. τ is unique although λ need not be: with two flat feet P_jj has
// rank 6 + n − k (23 of 29), and the six internal wrenches the feet can
// exert on each other take no motion; the minimum norm leaves them out.
//
// Sized once; compute() does not allocate.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>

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
  /// base: a singular KKT system, or a residual P (b − Sᵀ τ) above 1e-9 ‖b‖).
  bool torques(const Eigen::MatrixXd& mass, const Eigen::VectorXd& bias, const Eigen::VectorXd& nu_dot_star,
               Eigen::VectorXd& tau);
  /// λ with M ν̇* + h = Sᵀ τ + J_cᵀ λ of the last torques(): the wrench the
  /// contacts must supply.
  const Eigen::VectorXd& contact_wrench() const { return lambda_; }

 private:
  int n_, k_;
  Eigen::MatrixXd jc_, gram_, projector_, jc_pinv_t_, kkt_;
  Eigen::LLT<Eigen::MatrixXd> gram_llt_;
  Eigen::FullPivLU<Eigen::MatrixXd> kkt_rank_;  // its rank test (its solve allocates)
  Eigen::PartialPivLU<Eigen::MatrixXd> kkt_lu_;
  bool kkt_invertible_ = false;
  Eigen::VectorXd nu_dot_c_, rhs_, projected_, kkt_rhs_, kkt_solution_, residual_, lambda_, small_;
};

}  // namespace safeprio::control
