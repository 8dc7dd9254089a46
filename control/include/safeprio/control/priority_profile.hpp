// Soft task priorities α_i(t) (paper Eq. 2; docs/PAPER.md §2).
//
// Each task's priority is the authors' sigmoid of a normalized Gaussian-RBF
// blend: r_i(t) = Σ_k π_ik ψ_k(t) / Σ_k ψ_k(t), α_i(t) = S(r_i(t)), with
// ψ_k(t) = exp(−½ ((t − μ_k)/σ)²), μ_k = k T/(n_r − 1) and by default
// σ = T/(2 (n_r − 1)). All tasks share the basis, so it is evaluated once
// per time step. Parameters are task-major: π_ik is element i·n_r + k.
#pragma once

#include <Eigen/Core>

#include <vector>

namespace safeprio::control {

/// The authors' sigmoid S(r) = 1/(1 + e^{−(r−6)}) − 1/(1 + e^{6}): S(0) = 0
/// exactly, S → 1 − 1/(1 + e^6) ≈ 0.99753 as r → ∞.
double authors_sigmoid(double r);

/// The default RBF width σ = T / (2 (n_r − 1)) (T for a single RBF).
double default_rbf_width_s(int n_rbf, double duration_s);

class PriorityProfile {
 public:
  /// width_s <= 0 selects default_rbf_width_s. Throws std::invalid_argument
  /// for n_tasks < 1, n_rbf < 1 or duration_s <= 0.
  PriorityProfile(int n_tasks, int n_rbf, double duration_s, double width_s = 0.0);

  int task_count() const { return n_tasks_; }
  int rbf_count() const { return static_cast<int>(centres_s_.size()); }
  int parameter_count() const { return n_tasks_ * rbf_count(); }
  double width_s() const { return width_s_; }
  const Eigen::VectorXd& centres_s() const { return centres_s_; }

  /// Throws std::invalid_argument when the size is not parameter_count() or
  /// a value is not finite.
  void set_parameters(const Eigen::VectorXd& params);
  const Eigen::VectorXd& parameters() const { return params_; }

  /// Normalized basis ψ_k(t)/Σψ (dim n_r); stable for any t and width.
  void basis(double t_s, Eigen::Ref<Eigen::VectorXd> weights) const;
  /// α_i(t) for every task (dim task_count()). No allocation.
  void evaluate(double t_s, Eigen::Ref<Eigen::VectorXd> alpha);

  /// Fixes the time grid t_k = k·dt, k < steps, of the controller's steps and
  /// precomputes the basis there when steps·n_r ≤ kMostGridValues (else
  /// evaluate_step computes it as evaluate does). The basis does not depend
  /// on the parameters, so one grid serves every rollout of a scenario.
  void set_time_grid(int steps, double dt_s);
  /// α_i(k·dt): the same bits as evaluate(k·dt), at the cost of one dot
  /// product and one sigmoid per task when the grid is cached (none for a
  /// task whose parameters are all zero: its α is σ(0) at every t, and σ(0)
  /// is computed once). No allocation.
  void evaluate_step(int k, Eigen::Ref<Eigen::VectorXd> alpha);
  /// Cache bound, in basis values: 2 MB, e.g. 5 s at 1 ms with 50 RBFs.
  static constexpr long kMostGridValues = 1L << 18;

 private:
  int n_tasks_;
  double width_s_;
  Eigen::VectorXd centres_s_;
  Eigen::VectorXd params_;
  Eigen::VectorXd basis_;  ///< scratch for evaluate
  double grid_dt_s_ = 0.0;
  Eigen::MatrixXd grid_basis_;  ///< column k: basis(k·dt); empty when not cached
  /// Per task: its parameters are all (±)zero, so Σ w_k ψ_k = ±0 exactly
  /// (the basis is finite) and α = authors_sigmoid(0) = alpha_at_zero_.
  std::vector<char> zero_task_;
  double alpha_at_zero_ = authors_sigmoid(0.0);

  void blend(Eigen::Ref<Eigen::VectorXd> alpha) const;
};

}  // namespace safeprio::control
