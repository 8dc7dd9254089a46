// The contract between the simulator (engine/) and the controller (control/).
//
// The engine fills one DynamicsView per worker at every control step; the
// controller only reads it. Sizes are fixed when the view is created
// (`resize`), so filling it never allocates.
#pragma once

#include <Eigen/Core>

#include <cstdint>

#include <vector>

namespace safeprio::control {

/// Kinematics of one task frame or check point, in the world frame.
struct FrameState {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();      ///< x
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();    ///< ẋ = J q̇
  Eigen::Matrix<double, 3, Eigen::Dynamic> jacobian;         ///< J, 3 × dof (position rows)
  Eigen::Vector3d jdot_qdot_mps2 = Eigen::Vector3d::Zero();  ///< J̇ q̇
};

/// Angular kinematics of one task frame, in the world frame.
struct OrientationState {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();          ///< R: frame axes → world
  Eigen::Vector3d angular_velocity_radps = Eigen::Vector3d::Zero(); ///< ω = J_ω q̇
  Eigen::Matrix<double, 3, Eigen::Dynamic> jacobian;                ///< J_ω, 3 × dof (angular rows)
  Eigen::Vector3d jdot_qdot_radps2 = Eigen::Vector3d::Zero();       ///< J̇_ω q̇
};

/// τ = M(q) q̈ + f(q, q̇) at the state of the last filled view, one
/// recursive Newton–Euler pass, offered by the simulator. For the authors'
/// UF form every task torque is M y_i, so the controller's whole torque is
/// the inverse dynamics of the blended acceleration Σ α_i y_i (docs/PAPER.md §1.4)
/// and M never has to be formed. Must not allocate.
class InverseDynamics {
 public:
  virtual ~InverseDynamics() = default;
  virtual void inverse_dynamics(const Eigen::VectorXd& qdd, Eigen::VectorXd& tau) = 0;
};

/// Which of the view's dynamics terms a filler must compute this step;
/// q, q̇ and the frames' positions and velocities are always filled.
struct ViewRequest {
  bool mass_matrix = true;
  bool bias = true;
  /// Bit k: frame k's Jacobian and J̇ q̇ (a fixed base's frames 0 … 63; the
  /// others, and a floating base's, always). A frame whose bit is clear
  /// keeps the Jacobian and J̇ q̇ of an earlier fill: only a task with
  /// α_i = 0 this step, which reads neither, may leave its bit clear.
  std::uint64_t frame_jacobians = ~std::uint64_t{0};
};

/// Joint-space dynamics M(q) q̈ + f(q, q̇) = τ and the requested frames.
///
/// A floating-base view (resize with contact_rows ≥ 0) describes a free
/// root link held by contacts: the generalized velocity is
/// ν = (v_b, ω_b, q̇) of dim velocity_dim() = 6 + dof (v_b the root
/// origin's velocity, ω_b its angular velocity, world axes), M, h and every
/// Jacobian have 6 + dof rows or columns, and the contacts' rows J_c,
/// J̇_c ν are given: M ν̇ + h = Sᵀ τ + J_cᵀ λ, J_c ν̇ + J̇_c ν = 0
/// (docs/ENGINE.md "Floating base").
struct DynamicsView {
  double time_s = 0.0;
  Eigen::VectorXd q;            ///< joint positions, dim dof [rad or m]
  Eigen::VectorXd qd;           ///< joint velocities, dim dof
  Eigen::MatrixXd mass_matrix;  ///< M(q), dof × dof, symmetric positive definite
  Eigen::VectorXd bias;         ///< f(q, q̇) = Coriolis + centrifugal + gravity, dim dof [N m]
  std::vector<FrameState> frames;  ///< in the order the frames were requested
  std::vector<OrientationState> orientations;  ///< in the order the orientations were requested
  /// The robot's centre of mass c = Σ m_k c_k / Σ m_k (fixed base included),
  /// its velocity, J_c = Σ m_k J_k / Σ m_k over the moving bodies and J̇_c q̇;
  /// filled only when has_center_of_mass.
  FrameState center_of_mass;
  bool has_center_of_mass = false;
  /// Optional: inverse dynamics at this state (not owned; null when the
  /// filler offers none). Valid until the state changes.
  InverseDynamics* dynamics = nullptr;

  // --- Floating base only.
  bool floating_base = false;
  Eigen::Matrix3d base_rotation = Eigen::Matrix3d::Identity();  ///< root link axes → world
  Eigen::Vector3d base_position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d base_velocity_mps = Eigen::Vector3d::Zero();   ///< v_b
  Eigen::Vector3d base_omega_radps = Eigen::Vector3d::Zero();    ///< ω_b
  Eigen::MatrixXd contact_jacobian;  ///< J_c, contact rows × (6 + dof)
  Eigen::VectorXd contact_jdot_nu;   ///< J̇_c ν, contact rows

  DynamicsView() = default;
  DynamicsView(int dof, int n_frames, int n_orientations = 0, bool center_of_mass = false, int contact_rows = -1) {
    resize(dof, n_frames, n_orientations, center_of_mass, contact_rows);
  }

  /// Allocates every member for `dof` joints, `n_frames` position frames,
  /// `n_orientations` orientation frames and, when asked, the centre of mass, zeroed;
  /// contact_rows ≥ 0: a floating base with that many contact rows.
  void resize(int dof, int n_frames, int n_orientations = 0, bool center_of_mass = false, int contact_rows = -1);
  int dof() const { return static_cast<int>(q.size()); }
  /// Columns of the Jacobians: 6 + dof for a floating base, dof otherwise.
  int velocity_dim() const { return floating_base ? 6 + dof() : dof(); }
  int contact_rows() const { return static_cast<int>(contact_jdot_nu.size()); }
};

}  // namespace safeprio::control
