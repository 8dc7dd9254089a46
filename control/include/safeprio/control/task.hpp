// Elementary tasks of the multi-task controller (paper Sec. II-A).
//
// A task turns the current state into the pair (A, b) of the task-space
// equation A q̈ = b. The controller only sees this interface, so new tasks
// (orientation, centre of mass) are added by deriving from Task, never by
// touching the controller. compute() runs every control step: it must not
// allocate (A and b are preallocated by the caller with the sizes given by
// dimension() and the view's dof).
#pragma once

#include "safeprio/control/dynamics_view.hpp"

#include <Eigen/Core>

#include <string>

namespace safeprio::control {

class Task {
 public:
  explicit Task(std::string name) : name_(std::move(name)) {}
  virtual ~Task() = default;
  Task(const Task&) = delete;
  Task& operator=(const Task&) = delete;

  const std::string& name() const { return name_; }
  /// m, the number of task-space rows.
  virtual int dimension() const = 0;
  /// A (m × dof) and b (m) for the state in `view`.
  virtual void compute(const DynamicsView& view, Eigen::Ref<Eigen::MatrixXd> A,
                       Eigen::Ref<Eigen::VectorXd> b) const = 0;
  /// Task error (reference − current), dim m: what a recorder or fitness reads.
  virtual void error(const DynamicsView& view, Eigen::Ref<Eigen::VectorXd> e) const = 0;
  /// True when A is the identity for every state (lets the controller skip a
  /// pseudo-inverse: A⁺ = I).
  virtual bool jacobian_is_identity() const { return false; }

 private:
  std::string name_;
};

/// Regulation of one frame's (or point's) world position:
/// A = J_p, b = ẍ_d + K_d (ẋ_d − ẋ) + K_p (x_d − x) − J̇ q̇.
/// The frame is `view.frames[frame_index]`; the engine decides which body
/// point that is (frame origin or a point fixed in a link).
class CartesianPositionTask final : public Task {
 public:
  /// Gains are diagonal (per axis); throws std::invalid_argument for a
  /// negative gain or a negative frame index.
  CartesianPositionTask(std::string name, int frame_index, const Eigen::Vector3d& target_m,
                        const Eigen::Vector3d& kp_per_s2, const Eigen::Vector3d& kd_per_s);

  int dimension() const override { return 3; }
  void compute(const DynamicsView& view, Eigen::Ref<Eigen::MatrixXd> A,
               Eigen::Ref<Eigen::VectorXd> b) const override;
  void error(const DynamicsView& view, Eigen::Ref<Eigen::VectorXd> e) const override;

  /// Reference velocity and acceleration (zero for regulation to a fixed goal).
  void set_reference(const Eigen::Vector3d& target_m, const Eigen::Vector3d& velocity_mps,
                     const Eigen::Vector3d& acceleration_mps2);
  int frame_index() const { return frame_index_; }
  const Eigen::Vector3d& target_m() const { return target_m_; }

 private:
  int frame_index_;
  Eigen::Vector3d target_m_;
  Eigen::Vector3d target_velocity_mps_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d target_acceleration_mps2_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d kp_;
  Eigen::Vector3d kd_;
};

/// Joint posture: A = I, b = K_p (q_d − q) − K_d q̇.
class PostureTask final : public Task {
 public:
  /// target, kp and kd all of dim dof; throws std::invalid_argument on a size
  /// mismatch or a negative gain.
  PostureTask(std::string name, const Eigen::VectorXd& target_rad, const Eigen::VectorXd& kp_per_s2,
              const Eigen::VectorXd& kd_per_s);

  int dimension() const override { return static_cast<int>(target_.size()); }
  void compute(const DynamicsView& view, Eigen::Ref<Eigen::MatrixXd> A,
               Eigen::Ref<Eigen::VectorXd> b) const override;
  void error(const DynamicsView& view, Eigen::Ref<Eigen::VectorXd> e) const override;
  bool jacobian_is_identity() const override { return true; }
  const Eigen::VectorXd& target_rad() const { return target_; }

 private:
  Eigen::VectorXd target_;
  Eigen::VectorXd kp_;
  Eigen::VectorXd kd_;
};

}  // namespace safeprio::control
