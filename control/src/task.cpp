#include "safeprio/control/task.hpp"

#include <Eigen/Geometry>

#include <stdexcept>

namespace safeprio::control {
namespace {

void require_non_negative(const std::string& task, const char* what, const Eigen::VectorXd& gains) {
  if ((gains.array() < 0.0).any() || !gains.allFinite())
    throw std::invalid_argument("task '" + task + "': " + what + " gains must be finite and >= 0");
}

}  // namespace

CartesianPositionTask::CartesianPositionTask(std::string name, int frame_index,
                                             const Eigen::Vector3d& target_m,
                                             const Eigen::Vector3d& kp_per_s2,
                                             const Eigen::Vector3d& kd_per_s)
    : Task(std::move(name)), frame_index_(frame_index), target_m_(target_m), kp_(kp_per_s2), kd_(kd_per_s) {
  if (frame_index < 0) throw std::invalid_argument("task '" + this->name() + "': negative frame index");
  require_non_negative(this->name(), "kp", kp_);
  require_non_negative(this->name(), "kd", kd_);
}

void CartesianPositionTask::set_reference(const Eigen::Vector3d& target_m, const Eigen::Vector3d& velocity_mps,
                                          const Eigen::Vector3d& acceleration_mps2) {
  target_m_ = target_m;
  target_velocity_mps_ = velocity_mps;
  target_acceleration_mps2_ = acceleration_mps2;
}

void CartesianPositionTask::compute(const DynamicsView& view, Eigen::Ref<Eigen::MatrixXd> A,
                                    Eigen::Ref<Eigen::VectorXd> b) const {
  A = view.frames[static_cast<std::size_t>(frame_index_)].jacobian;
  compute_rhs(view, b);
}

bool CartesianPositionTask::compute_rhs(const DynamicsView& view, Eigen::Ref<Eigen::VectorXd> b) const {
  const FrameState& frame = view.frames[static_cast<std::size_t>(frame_index_)];
  b = target_acceleration_mps2_ + kd_.cwiseProduct(target_velocity_mps_ - frame.velocity_mps) +
      kp_.cwiseProduct(target_m_ - frame.position_m) - frame.jdot_qdot_mps2;
  return true;
}

const Eigen::Matrix<double, 3, Eigen::Dynamic>* CartesianPositionTask::view_jacobian(const DynamicsView& view) const {
  return &view.frames[static_cast<std::size_t>(frame_index_)].jacobian;
}

void CartesianPositionTask::error(const DynamicsView& view, Eigen::Ref<Eigen::VectorXd> e) const {
  e = target_m_ - view.frames[static_cast<std::size_t>(frame_index_)].position_m;
}

Eigen::Vector3d rotation_log(const Eigen::Matrix3d& rotation) {
  const Eigen::AngleAxisd angle_axis(rotation);
  return angle_axis.angle() * angle_axis.axis();
}

CartesianOrientationTask::CartesianOrientationTask(std::string name, int orientation_index,
                                                   const Eigen::Matrix3d& target_rotation,
                                                   const Eigen::Vector3d& kp_per_s2, const Eigen::Vector3d& kd_per_s)
    : Task(std::move(name)), index_(orientation_index), target_(target_rotation), kp_(kp_per_s2), kd_(kd_per_s) {
  if (orientation_index < 0) throw std::invalid_argument("task '" + this->name() + "': negative orientation index");
  if (!target_.allFinite() || (target_.transpose() * target_ - Eigen::Matrix3d::Identity()).norm() > 1e-9 ||
      target_.determinant() < 0.0)
    throw std::invalid_argument("task '" + this->name() + "': the target is not a rotation matrix");
  require_non_negative(this->name(), "kp", kp_);
  require_non_negative(this->name(), "kd", kd_);
}

void CartesianOrientationTask::compute(const DynamicsView& view, Eigen::Ref<Eigen::MatrixXd> A,
                                       Eigen::Ref<Eigen::VectorXd> b) const {
  const OrientationState& o = view.orientations[static_cast<std::size_t>(index_)];
  A = o.jacobian;
  const Eigen::Vector3d e = rotation_log(target_ * o.rotation.transpose());
  b = kp_.cwiseProduct(e) - kd_.cwiseProduct(o.angular_velocity_radps) - o.jdot_qdot_radps2;
}

void CartesianOrientationTask::error(const DynamicsView& view, Eigen::Ref<Eigen::VectorXd> e) const {
  e = rotation_log(target_ * view.orientations[static_cast<std::size_t>(index_)].rotation.transpose());
}

CenterOfMassTask::CenterOfMassTask(std::string name, const Eigen::Vector3d& target_m, const Eigen::Vector3d& kp_per_s2,
                                   const Eigen::Vector3d& kd_per_s)
    : Task(std::move(name)), target_m_(target_m), kp_(kp_per_s2), kd_(kd_per_s) {
  require_non_negative(this->name(), "kp", kp_);
  require_non_negative(this->name(), "kd", kd_);
}

void CenterOfMassTask::compute(const DynamicsView& view, Eigen::Ref<Eigen::MatrixXd> A,
                               Eigen::Ref<Eigen::VectorXd> b) const {
  eigen_assert(view.has_center_of_mass);
  const FrameState& c = view.center_of_mass;
  A = c.jacobian;
  b = kp_.cwiseProduct(target_m_ - c.position_m) - kd_.cwiseProduct(c.velocity_mps) - c.jdot_qdot_mps2;
}

void CenterOfMassTask::error(const DynamicsView& view, Eigen::Ref<Eigen::VectorXd> e) const {
  e = target_m_ - view.center_of_mass.position_m;
}

PostureTask::PostureTask(std::string name, const Eigen::VectorXd& target_rad, const Eigen::VectorXd& kp_per_s2,
                         const Eigen::VectorXd& kd_per_s)
    : Task(std::move(name)), target_(target_rad), kp_(kp_per_s2), kd_(kd_per_s) {
  if (kp_.size() != target_.size() || kd_.size() != target_.size())
    throw std::invalid_argument("task '" + this->name() + "': target, kp and kd must have the same size (" +
                                std::to_string(target_.size()) + ")");
  require_non_negative(this->name(), "kp", kp_);
  require_non_negative(this->name(), "kd", kd_);
}

void PostureTask::compute(const DynamicsView& view, Eigen::Ref<Eigen::MatrixXd> A,
                          Eigen::Ref<Eigen::VectorXd> b) const {
  // A = I, or [0 I] on a floating base (the joint columns of ν).
  A.setZero();
  A.rightCols(view.dof()).setIdentity();
  compute_rhs(view, b);
}

bool PostureTask::compute_rhs(const DynamicsView& view, Eigen::Ref<Eigen::VectorXd> b) const {
  b = kp_.cwiseProduct(target_ - view.q) - kd_.cwiseProduct(view.qd);
  return true;
}

void PostureTask::error(const DynamicsView& view, Eigen::Ref<Eigen::VectorXd> e) const { e = target_ - view.q; }

}  // namespace safeprio::control
