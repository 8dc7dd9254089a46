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
#pragma once

#include "safeprio/control/dynamics_view.hpp"
#include "safeprio/control/task.hpp"
#include "safeprio/control/unified_framework.hpp"

#include <memory>
#include <vector>

namespace safeprio::control {

class MultiTaskController {
 public:
  /// One settings entry per task. Throws std::invalid_argument when the
  /// counts differ, a task is null, or dof < 1.
  MultiTaskController(int dof, std::vector<std::unique_ptr<Task>> tasks, std::vector<TaskTorqueSettings> settings);

  int dof() const { return dof_; }
  int task_count() const { return static_cast<int>(tasks_.size()); }
  const Task& task(int i) const { return *tasks_[static_cast<std::size_t>(i)]; }
  Task& task(int i) { return *tasks_[static_cast<std::size_t>(i)]; }
  const TaskTorqueSettings& settings(int i) const { return solvers_[static_cast<std::size_t>(i)].settings(); }

  /// u (dim dof) for the state in `view` and the priorities `alpha` (dim
  /// task_count()). A task whose α_i is exactly 0 is skipped (its u_i is left
  /// zero). Returns false, leaving u unspecified, when M is not positive
  /// definite and a task needed its factor. No allocation.
  bool compute(const DynamicsView& view, const Eigen::VectorXd& alpha, Eigen::Ref<Eigen::VectorXd> u);

  /// True when compute() can take the inverse-dynamics path (every task
  /// uses the authors' metric).
  bool supports_inverse_dynamics() const { return all_act_through_mass_matrix_; }
  /// What a view filler must compute for compute(): nothing but the frames
  /// when the view will carry InverseDynamics and the path applies.
  ViewRequest view_request(bool view_has_inverse_dynamics) const;

  /// u_i of the last compute() on the mass-matrix path (zero when skipped),
  /// dim dof. The inverse-dynamics path leaves it zero and fills
  /// task_acceleration() instead.
  const Eigen::VectorXd& task_torque(int i) const { return task_torques_[static_cast<std::size_t>(i)]; }
  /// y_i with u_i = M y_i of the last compute() on the inverse-dynamics path.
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
  bool all_act_through_mass_matrix_ = true;
};

}  // namespace safeprio::control
