// Per-task torque of the Unified Framework (paper Sec. II-A; docs/PAPER.md §1.2–1.3).
//
// The UF torque minimizes uᵀ N u subject to A M⁻¹ u = b. Writing the metric
// as N⁻¹ = S Sᵀ and X = A M⁻¹ S, every variant is u = S y with
//   λ = 0:  y = X⁺ b                       (rank-revealing pseudo-inverse)
//   λ > 0:  y = Xᵀ (λ I + X Xᵀ)⁻¹ b        (the paper's regularized closed form)
// so u = N⁻¹ M̃ᵀ (λ I + M̃ N⁻¹ M̃ᵀ)⁻¹ b with M̃ = A M⁻¹, and λ → 0 gives the
// pseudo-inverse form.
//
// λ convention: as in the authors' code, λ multiplies the identity (λ = 0 is
// the unregularized branch). The paper prints I λ⁻¹, which would make λ = 0
// the infinitely damped case; we follow the code that produced the results.
//
// Bias: the paper's formula carries b + M̃ f; here the task torque is built
// from b alone and the controller adds f once (u = Σ α_i u_i + f), which is
// what the authors ran (their λ = 0 branch). Keeping M̃ f inside as well would
// compensate gravity twice whenever Σ α_i ≠ 0.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "safeprio/control/pseudo_inverse.hpp"

#include <string>

namespace safeprio::control {

/// The metric N of the UF torque.
enum class Metric {
  /// N^(-1/2) = M (S = M, X = A): u = M A⁺ b. What the authors ran.
  kAuthors,
  /// N⁻¹ = M (S = L with M = L Lᵀ): u = Aᵀ (λ I + A M⁻¹ Aᵀ)⁻¹ b, the
  /// dynamically consistent (operational-space) torque.
  kInertia,
  /// N = I (S = I, X = A M⁻¹): the minimum-norm torque.
  kIdentity,
};

/// "authors", "inertia", "identity"; throws std::invalid_argument otherwise.
Metric parse_metric(const std::string& name);
const char* metric_name(Metric metric);

struct TaskTorqueSettings {
  Metric metric = Metric::kAuthors;
  double lambda = 0.0;  ///< regularization, >= 0; 0 selects the pseudo-inverse
  /// λ = 0 only: directions whose pivot in the rank-revealing QR of X is
  /// below pinv_tolerance × the largest pivot count as null (the pivots track
  /// the singular values; see pseudo_inverse.hpp).
  double pinv_tolerance = 1e-10;
};

/// Factorization of M shared by all tasks of one control step.
struct InertiaFactor {
  Eigen::LLT<Eigen::MatrixXd> llt;
  explicit InertiaFactor(int dof) : llt(dof) {}
  /// Throws nothing; returns false when M is not positive definite.
  bool factor(const Eigen::MatrixXd& mass_matrix) {
    llt.compute(mass_matrix);
    return llt.info() == Eigen::Success;
  }
};

/// Workspace and settings for one task's torque; all buffers sized once.
class UnifiedFrameworkSolver {
 public:
  /// Throws std::invalid_argument for a negative λ or a non-positive tolerance.
  UnifiedFrameworkSolver(int task_dim, int dof, const TaskTorqueSettings& settings);

  const TaskTorqueSettings& settings() const { return settings_; }
  /// Whether solve() reads the factor (every metric but kAuthors).
  bool needs_factor() const { return settings_.metric != Metric::kAuthors; }
  /// True for kAuthors: u = M y with y from solve_acceleration(), so the
  /// controller may blend accelerations and run inverse dynamics once.
  bool acts_through_mass_matrix() const { return settings_.metric == Metric::kAuthors; }

  /// u (dim dof) for A (m × dof), b (m) and M. `factor` must hold the
  /// Cholesky factor of `mass_matrix` when needs_factor(). No allocation.
  /// `a_is_identity` lets the posture task skip the pseudo-inverse.
  void solve(const Eigen::MatrixXd& mass_matrix, const InertiaFactor& factor, const Eigen::MatrixXd& A,
             const Eigen::VectorXd& b, bool a_is_identity, Eigen::Ref<Eigen::VectorXd> u);

  /// kAuthors only: the joint acceleration y with u = M y (y = A⁺ b for
  /// λ = 0, Aᵀ(λ I + A Aᵀ)⁻¹ b otherwise). No allocation.
  void solve_acceleration(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::VectorXd& b, bool a_is_identity,
                          Eigen::Ref<Eigen::VectorXd> y);

  /// Numerical rank of X found by the last λ = 0 solve.
  int last_rank() const { return last_rank_; }

 private:
  void solve_y(const Eigen::VectorXd& b);

  TaskTorqueSettings settings_;
  Eigen::MatrixXd x_;       ///< X, m × dof
  Eigen::MatrixXd xt_;      ///< Xᵀ, dof × m
  Eigen::VectorXd y_;       ///< dof
  Eigen::VectorXd tmp_m_;   ///< m
  Eigen::MatrixXd gram_;    ///< λ I + X Xᵀ, m × m
  Eigen::LLT<Eigen::MatrixXd> gram_llt_;
  PseudoInverseSolver pinv_;
  int last_rank_ = 0;
};

}  // namespace safeprio::control
