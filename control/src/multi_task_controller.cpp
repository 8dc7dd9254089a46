#include "safeprio/control/multi_task_controller.hpp"

#include <stdexcept>
#include <string>

namespace safeprio::control {

MultiTaskController::MultiTaskController(int dof, std::vector<std::unique_ptr<Task>> tasks,
                                         std::vector<TaskTorqueSettings> settings, int contact_rows)
    : dof_(dof),
      tasks_(std::move(tasks)),
      qdd_(Eigen::VectorXd::Zero(dof > 0 ? dof : 1)),
      tau_(Eigen::VectorXd::Zero(dof > 0 ? dof : 1)),
      factor_(dof > 0 ? dof : 1) {
  if (dof < 1) throw std::invalid_argument("controller: dof must be >= 1");
  if (settings.size() != tasks_.size())
    throw std::invalid_argument("controller: " + std::to_string(tasks_.size()) + " tasks but " +
                                std::to_string(settings.size()) + " torque settings");
  // A floating base's tasks act on ν = (v_b, ω_b, q̇): 6 + dof columns.
  const int columns = contact_rows >= 0 ? 6 + dof : dof;
  if (contact_rows >= 0) floating_ = std::make_unique<Floating>(dof, contact_rows);
  solvers_.reserve(tasks_.size());
  for (std::size_t i = 0; i < tasks_.size(); ++i) {
    if (!tasks_[i]) throw std::invalid_argument("controller: task " + std::to_string(i) + " is null");
    const int m = tasks_[i]->dimension();
    if (floating_ && settings[i].metric != Metric::kAuthors)
      throw std::invalid_argument("controller: task '" + tasks_[i]->name() + "': a floating base takes the authors' "
                                  "metric only (the contact-consistent blend is one of accelerations)");
    solvers_.emplace_back(m, columns, settings[i]);
    if (floating_) {
      floating_->projected.emplace_back(Eigen::MatrixXd::Zero(m, columns));
      floating_->rhs.emplace_back(Eigen::VectorXd::Zero(m));
    }
    any_needs_factor_ = any_needs_factor_ || solvers_.back().needs_factor();
    all_act_through_mass_matrix_ = all_act_through_mass_matrix_ && solvers_.back().acts_through_mass_matrix();
    // Identity tasks keep A = I from here on (compute() writes the same).
    a_.emplace_back(Eigen::MatrixXd::Zero(m, columns));
    if (tasks_[i]->jacobian_is_identity() && !floating_) a_.back().setIdentity();
    b_.emplace_back(Eigen::VectorXd::Zero(m));
    task_torques_.emplace_back(Eigen::VectorXd::Zero(dof));
    task_accelerations_.emplace_back(Eigen::VectorXd::Zero(columns));
    const int frame = tasks_[i]->view_frame();
    task_frame_bits_.push_back(frame >= 0 && frame < 64 ? std::uint64_t{1} << frame : 0);
    frames_of_no_task_ &= ~task_frame_bits_.back();
  }
}

ViewRequest MultiTaskController::view_request(bool view_has_inverse_dynamics) const {
  if (view_has_inverse_dynamics && all_act_through_mass_matrix_ && !floating_) return {false, false};
  return {};
}

void MultiTaskController::request_frames(const Eigen::VectorXd& alpha, ViewRequest& request) const {
  std::uint64_t needed = frames_of_no_task_;
  for (std::size_t i = 0; i < tasks_.size(); ++i)
    if (task_frame_bits_[i] != 0 && alpha(static_cast<Eigen::Index>(i)) != 0.0) needed |= task_frame_bits_[i];
  request.frame_jacobians = needed;
}

const Eigen::VectorXd& MultiTaskController::floating_acceleration() const {
  if (!floating_) throw std::logic_error("floating_acceleration: not a floating-base controller");
  return floating_->nu_dot;
}

const ProjectedInverseDynamics& MultiTaskController::contacts() const {
  if (!floating_) throw std::logic_error("contacts: not a floating-base controller");
  return floating_->contacts;
}

// docs/ENGINE.md "Floating base: the multi-task controller".
bool MultiTaskController::compute_floating(const DynamicsView& view, const Eigen::VectorXd& alpha,
                                           Eigen::Ref<Eigen::VectorXd> u) {
  Floating& f = *floating_;
  eigen_assert(view.floating_base && view.dof() == dof_ && view.contact_rows() == f.contacts.contact_rows());
  if (!f.contacts.set_contacts(view.contact_jacobian, view.contact_jdot_nu)) return false;
  const Eigen::MatrixXd& projector = f.contacts.projector();
  const Eigen::VectorXd& nu_dot_c = f.contacts.constraint_acceleration();
  f.nu_dot = nu_dot_c;
  for (std::size_t i = 0; i < tasks_.size(); ++i) {
    const double a = alpha(static_cast<Eigen::Index>(i));
    task_accelerations_[i].setZero();
    if (a == 0.0) continue;  // y_i stays 0
    tasks_[i]->compute(view, a_[i], b_[i]);
    f.projected[i].noalias() = a_[i] * projector;
    f.rhs[i] = b_[i];
    f.rhs[i].noalias() -= a_[i] * nu_dot_c;
    solvers_[i].solve_acceleration(f.projected[i], f.rhs[i], false, task_accelerations_[i]);
    f.nu_dot += a * task_accelerations_[i];
  }
  if (!f.contacts.torques(view.mass_matrix, view.bias, f.nu_dot, f.tau)) return false;
  u = f.tau;
  return true;
}

bool MultiTaskController::compute(const DynamicsView& view, const Eigen::VectorXd& alpha,
                                  Eigen::Ref<Eigen::VectorXd> u) {
  if (floating_) return compute_floating(view, alpha, u);
  if (view.dynamics && all_act_through_mass_matrix_) {
    qdd_.setZero();
    if (!task_torques_zero_) {  // this path leaves every u_i zero
      for (auto& torque : task_torques_) torque.setZero();
      task_torques_zero_ = true;
    }
    for (std::size_t i = 0; i < tasks_.size(); ++i) {
      const double a = alpha(static_cast<Eigen::Index>(i));
      if (a == 0.0) {
        task_accelerations_[i].setZero();
        continue;
      }
      // A = I (set once) or the view's Jacobian: only b needs computing.
      const Task& task = *tasks_[i];
      const bool identity = task.jacobian_is_identity();
      const Eigen::Matrix<double, 3, Eigen::Dynamic>* jacobian = identity ? nullptr : task.view_jacobian(view);
      if ((identity || jacobian) && task.compute_rhs(view, b_[i])) {
        if (jacobian) solvers_[i].solve_acceleration(*jacobian, b_[i], false, task_accelerations_[i]);
        else solvers_[i].solve_acceleration(a_[i], b_[i], true, task_accelerations_[i]);
      } else {
        task.compute(view, a_[i], b_[i]);
        solvers_[i].solve_acceleration(a_[i], b_[i], identity, task_accelerations_[i]);
      }
      qdd_ += a * task_accelerations_[i];
    }
    view.dynamics->inverse_dynamics(qdd_, tau_);
    u = tau_;
    return true;
  }
  if (any_needs_factor_ && !factor_.factor(view.mass_matrix)) return false;
  u = view.bias;
  task_torques_zero_ = false;
  for (std::size_t i = 0; i < tasks_.size(); ++i) {
    const double a = alpha(static_cast<Eigen::Index>(i));
    if (a == 0.0) {
      task_torques_[i].setZero();
      continue;
    }
    tasks_[i]->compute(view, a_[i], b_[i]);
    solvers_[i].solve(view.mass_matrix, factor_, a_[i], b_[i], tasks_[i]->jacobian_is_identity(), task_torques_[i]);
    u += a * task_torques_[i];
  }
  return true;
}

}  // namespace safeprio::control
