// The soft-priority multi-task torque controller (paper Eq. 1; docs/PAPER.md §1.3):
// u = Σ_i α_i u_i + f, with u_i the Unified-Framework torque of task i and f
// the bias (Coriolis, centrifugal, gravity) added once. Limits are not
// enforced here: they are constraints of the optimization.
//
// Two evaluation paths give the same torque (to round-off):
// - mass-matrix path: u_i from M (and its Cholesky factor when a metric
//   needs it), then u = f + Σ α_i u_i;
// - inverse-dynamics path, taken when every task uses the authors' metric
//   and the view offers InverseDynamics: u_i = M y_i for all tasks, so
//   u = ID(q, q̇, Σ α_i y_i) in one Newton–Euler pass, with neither M nor f
//   formed (view_request() tells the filler to skip them).
//
// A floating-base controller (constructed with contact_rows ≥ 0, the
// authors' metric only) blends the tasks in the contact-consistent way of
// docs/ENGINE.md "Floating base: the multi-task controller": with
// N_c = I − J_c⁺ J_c and ν̇_c = −J_c⁺ J̇_c ν, task i's acceleration is
// y_i = (A_i N_c)⁺ (b_i − A_i ν̇_c) (λ > 0: its regularized form), the
// blend ν̇* = ν̇_c + Σ α_i y_i keeps the contacts for every α, and the
// torques on the actuated joints are the projected inverse dynamics of ν̇*,
// τ = (P Sᵀ)⁺ P (M ν̇* + h) = τ_c + Σ α_i τ_i (ProjectedInverseDynamics).
#pragma once

#include "safeprio/control/dynamics_view.hpp"
#include "safeprio/control/projected_inverse_dynamics.hpp"
#include "safeprio/control/task.hpp"
#include "safeprio/control/unified_framework.hpp"

#include <cstdint>
#include <memory>
#include <vector>

namespace safeprio::control {

class MultiTaskController {
 public:
  /// One settings entry per task. Throws std::invalid_argument when the
  /// counts differ, a task is null, or dof < 1.
  /// contact_rows ≥ 0: a floating base held by that many contact rows (its
  /// views must be floating-base views with those rows; every task must use
  /// the authors' metric, otherwise std::invalid_argument).
  MultiTaskController(int dof, std::vector<std::unique_ptr<Task>> tasks, std::vector<TaskTorqueSettings> settings,
                      int contact_rows = -1);

  int dof() const { return dof_; }
  bool floating_base() const { return floating_ != nullptr; }
  int task_count() const { return static_cast<int>(tasks_.size()); }
  const Task& task(int i) const { return *tasks_[static_cast<std::size_t>(i)]; }
  Task& task(int i) { return *tasks_[static_cast<std::size_t>(i)]; }
  const TaskTorqueSettings& settings(int i) const { return solvers_[static_cast<std::size_t>(i)].settings(); }

  /// u (dim dof) for the state in `view` and the priorities `alpha` (dim
  /// task_count()). A task whose α_i is exactly 0 is skipped (its u_i is left
  /// zero). Returns false, leaving u unspecified, when M is not positive
  /// definite and a task needed its factor, or, on a floating base, when
  /// the contacts are rank-deficient or cannot hold the base (torques below).
  /// No allocation.
  bool compute(const DynamicsView& view, const Eigen::VectorXd& alpha, Eigen::Ref<Eigen::VectorXd> u);

  /// Floating base: ν̇* = ν̇_c + Σ α_i y_i of the last compute() (dim 6 + dof),
  /// and the solver that turned it into torques (ν̇_c, P, λ).
  const Eigen::VectorXd& floating_acceleration() const;
  const ProjectedInverseDynamics& contacts() const;

  /// True when compute() can take the inverse-dynamics path (every task
  /// uses the authors' metric).
  bool supports_inverse_dynamics() const { return all_act_through_mass_matrix_; }
  /// What a view filler must compute for compute(): nothing but the frames
  /// when the view will carry InverseDynamics and the path applies.
  ViewRequest view_request(bool view_has_inverse_dynamics) const;
  /// Clears in request.frame_jacobians the bits of the frames that only
  /// tasks with α_i = 0 read (compute() skips those tasks), and sets the
  /// others: the frame Jacobians compute(view, alpha, …) needs.
  void request_frames(const Eigen::VectorXd& alpha, ViewRequest& request) const;

  /// u_i of the last compute() on the mass-matrix path (zero when skipped),
  /// dim dof. The inverse-dynamics path leaves it zero and fills
  /// task_acceleration() instead.
  const Eigen::VectorXd& task_torque(int i) const { return task_torques_[static_cast<std::size_t>(i)]; }
  /// y_i with u_i = M y_i of the last compute() on the inverse-dynamics path
  /// (floating base: y_i of the blend, dim 6 + dof).
  const Eigen::VectorXd& task_acceleration(int i) const { return task_accelerations_[static_cast<std::size_t>(i)]; }
  /// A_i and b_i of the last compute().
  const Eigen::MatrixXd& task_matrix(int i) const { return a_[static_cast<std::size_t>(i)]; }
  const Eigen::VectorXd& task_vector(int i) const { return b_[static_cast<std::size_t>(i)]; }

 private:
  int dof_;
  std::vector<std::unique_ptr<Task>> tasks_;
  std::vector<UnifiedFrameworkSolver> solvers_;
  std::vector<Eigen::MatrixXd> a_;
  std::vector<Eigen::VectorXd> b_;
  std::vector<Eigen::VectorXd> task_torques_;
  std::vector<Eigen::VectorXd> task_accelerations_;
  Eigen::VectorXd qdd_, tau_;
  InertiaFactor factor_;
  bool task_torques_zero_ = true;  ///< every task_torques_[i] is zero
  bool any_needs_factor_ = false;
  /// Per task, the bit of the view frame it reads (0: none); the bits of
  /// the frames no task reads (request_frames always sets them).
  std::vector<std::uint64_t> task_frame_bits_;
  std::uint64_t frames_of_no_task_ = ~std::uint64_t{0};
  bool all_act_through_mass_matrix_ = true;
  struct Floating {
    ProjectedInverseDynamics contacts;
    Eigen::VectorXd nu_dot, tau;
    std::vector<Eigen::MatrixXd> projected;  ///< A_i N_c per task
    std::vector<Eigen::VectorXd> rhs;        ///< b_i − A_i ν̇_c per task
    Floating(int joints, int contact_rows) : contacts(joints, contact_rows), nu_dot(6 + joints), tau(joints) {}
  };
  std::unique_ptr<Floating> floating_;
  bool compute_floating(const DynamicsView& view, const Eigen::VectorXd& alpha, Eigen::Ref<Eigen::VectorXd> u);
};

}  // namespace safeprio::control
