// The contract between the simulator (engine/) and the controller (control/).
//
// The engine fills one DynamicsView per worker at every control step; the
// controller only reads it. Sizes are fixed when the view is created
// (`resize`), so filling it never allocates.
#pragma once

#include <Eigen/Core>

#include <vector>

namespace safeprio::control {

/// Kinematics of one task frame or check point, in the world frame.
struct FrameState {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();      ///< x
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();    ///< ẋ = J q̇
  Eigen::Matrix<double, 3, Eigen::Dynamic> jacobian;         ///< J, 3 × dof (position rows)
  Eigen::Vector3d jdot_qdot_mps2 = Eigen::Vector3d::Zero();  ///< J̇ q̇
};

/// Joint-space dynamics M(q) q̈ + f(q, q̇) = τ and the requested frames.
struct DynamicsView {
  double time_s = 0.0;
  Eigen::VectorXd q;            ///< joint positions, dim dof [rad or m]
  Eigen::VectorXd qd;           ///< joint velocities, dim dof
  Eigen::MatrixXd mass_matrix;  ///< M(q), dof × dof, symmetric positive definite
  Eigen::VectorXd bias;         ///< f(q, q̇) = Coriolis + centrifugal + gravity, dim dof [N m]
  std::vector<FrameState> frames;  ///< in the order the frames were requested

  DynamicsView() = default;
  DynamicsView(int dof, int n_frames) { resize(dof, n_frames); }

  /// Allocates every member for `dof` joints and `n_frames` frames, zeroed.
  void resize(int dof, int n_frames);
  int dof() const { return static_cast<int>(q.size()); }
};

}  // namespace safeprio::control
