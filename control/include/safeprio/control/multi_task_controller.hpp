// The soft-priority multi-task torque controller (paper Eq. 1; FACTS §1):
// u = Σ_i α_i u_i + f, with u_i the Unified-Framework torque of task i and f
// the bias (Coriolis, centrifugal, gravity) added once. Limits are not
// enforced here: they are constraints of the optimization.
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

  /// u_i of the last compute() (zero when skipped), dim dof.
  const Eigen::VectorXd& task_torque(int i) const { return task_torques_[static_cast<std::size_t>(i)]; }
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
  InertiaFactor factor_;
  bool any_needs_factor_ = false;
};

}  // namespace safeprio::control
