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
  /// A (m × view.velocity_dim(): dof, or 6 + dof on a floating base) and
  /// b (m) for the state in `view`.
  virtual void compute(const DynamicsView& view, Eigen::Ref<Eigen::MatrixXd> A,
                       Eigen::Ref<Eigen::VectorXd> b) const = 0;
  /// Task error (reference − current), dim m: what a recorder or fitness reads.
  virtual void error(const DynamicsView& view, Eigen::Ref<Eigen::VectorXd> e) const = 0;
  /// True when A is the identity for every state (lets the controller skip a
  /// pseudo-inverse: A⁺ = I).
  virtual bool jacobian_is_identity() const { return false; }
  /// For a task whose A is the identity or a Jacobian the view already holds
  /// (view_jacobian()): b alone, the same values compute() writes, so a
  /// controller can skip copying A. Returns false when the task does not
  /// offer it (then call compute()).
  virtual bool compute_rhs(const DynamicsView& view, Eigen::Ref<Eigen::VectorXd> b) const {
    (void)view;
    (void)b;
    return false;
  }
  /// The index of the view frame whose Jacobian compute() reads, or −1
  /// (none, or not a view frame).
  virtual int view_frame() const { return -1; }
  /// The view's own matrix that compute() copies into A, or nullptr.
  virtual const Eigen::Matrix<double, 3, Eigen::Dynamic>* view_jacobian(const DynamicsView& view) const {
    (void)view;
    return nullptr;
  }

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
  bool compute_rhs(const DynamicsView& view, Eigen::Ref<Eigen::VectorXd> b) const override;
  const Eigen::Matrix<double, 3, Eigen::Dynamic>* view_jacobian(const DynamicsView& view) const override;
  int view_frame() const override { return frame_index_; }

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

/// The rotation vector θ n of a rotation matrix (the matrix logarithm,
/// log(R) = [θ n]×), θ in [0, π]. No allocation.
Eigen::Vector3d rotation_log(const Eigen::Matrix3d& rotation);

/// Regulation of one frame's orientation to a target rotation R_d (world):
/// e = log(R_d Rᵀ) (the rotation vector taking R to R_d, world axes),
/// A = J_ω, b = K_p e − K_d ω − J̇_ω q̇ (ω_d = 0, ω̇_d = 0).
/// The frame is `view.orientations[orientation_index]`.
class CartesianOrientationTask final : public Task {
 public:
  /// Throws std::invalid_argument for a negative gain, a negative index or a
  /// target that is not a rotation (|RᵀR − I| > 1e-9 or det R < 0).
  CartesianOrientationTask(std::string name, int orientation_index, const Eigen::Matrix3d& target_rotation,
                           const Eigen::Vector3d& kp_per_s2, const Eigen::Vector3d& kd_per_s);

  int dimension() const override { return 3; }
  void compute(const DynamicsView& view, Eigen::Ref<Eigen::MatrixXd> A,
               Eigen::Ref<Eigen::VectorXd> b) const override;
  void error(const DynamicsView& view, Eigen::Ref<Eigen::VectorXd> e) const override;
  int orientation_index() const { return index_; }
  const Eigen::Matrix3d& target_rotation() const { return target_; }

 private:
  int index_;
  Eigen::Matrix3d target_;
  Eigen::Vector3d kp_;
  Eigen::Vector3d kd_;
};

/// Regulation of the robot's centre of mass (`view.center_of_mass`, which the
/// filler must provide): A = J_c, b = K_p (c_d − c) − K_d ċ − J̇_c q̇.
class CenterOfMassTask final : public Task {
 public:
  /// Throws std::invalid_argument for a negative gain.
  CenterOfMassTask(std::string name, const Eigen::Vector3d& target_m, const Eigen::Vector3d& kp_per_s2,
                   const Eigen::Vector3d& kd_per_s);

  int dimension() const override { return 3; }
  void compute(const DynamicsView& view, Eigen::Ref<Eigen::MatrixXd> A,
               Eigen::Ref<Eigen::VectorXd> b) const override;
  void error(const DynamicsView& view, Eigen::Ref<Eigen::VectorXd> e) const override;
  const Eigen::Vector3d& target_m() const { return target_m_; }

 private:
  Eigen::Vector3d target_m_;
  Eigen::Vector3d kp_;
  Eigen::Vector3d kd_;
};

/// Joint posture: A = I, b = K_p (q_d − q) − K_d q̇. On a floating-base
/// view A = [0 I] (the joint columns of ν); jacobian_is_identity() speaks of
/// the fixed base.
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
  bool compute_rhs(const DynamicsView& view, Eigen::Ref<Eigen::VectorXd> b) const override;
  const Eigen::VectorXd& target_rad() const { return target_; }

 private:
  Eigen::VectorXd target_;
  Eigen::VectorXd kp_;
  Eigen::VectorXd kd_;
};

}  // namespace safeprio::control
