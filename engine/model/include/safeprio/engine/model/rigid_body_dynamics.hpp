// Recursive kinematics and dynamics on a RobotModel (all in world coordinates).
//
// Pinocchio-style: algorithms take the immutable model and a per-worker
// workspace, and write into preallocated outputs, so none of them allocates.
// `forward_kinematics` must run first for the current (q, q̇); everything else
// reads the poses, velocities and velocity-product accelerations it caches.
//   mass_matrix:   composite-rigid-body algorithm, O(n · depth)
//   bias:          recursive Newton–Euler with q̈ = 0 (gravity + Coriolis + centrifugal)
//   inverse_dynamics: recursive Newton–Euler, τ = M q̈ + f
//   point kinematics: x, ẋ, 3 × n position Jacobian, J̇ q̇ of points fixed on bodies
//   frame orientation and centre-of-mass kinematics: the same for R / ω and c
// The root link sits at model.base_pose() in the world.
//
// Floating base (the `_floating` variants, docs/ENGINE.md "Floating base"):
// the root link is a free body at a BaseState, generalized velocities
// ν = (v_b, ω_b, q̇) ∈ R^(6+n) (the root link origin's velocity and the
// angular velocity, world axes, then the joints), and the same recursions
// run with the moving base as the root bodies' parent.
#pragma once

#include "safeprio/engine/model/robot_model.hpp"

#include <Eigen/Core>

#include <vector>

namespace safeprio::engine {

struct BodyState {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< body frame → world
  Eigen::Vector3d origin_m = Eigen::Vector3d::Zero();      ///< body origin, world
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();         ///< joint axis, world
  Eigen::Vector3d com_m = Eigen::Vector3d::Zero();         ///< centre of mass, world
  Eigen::Vector3d omega_radps = Eigen::Vector3d::Zero();   ///< angular velocity
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();  ///< velocity of the origin
  Eigen::Vector3d alpha_bias = Eigen::Vector3d::Zero();    ///< angular acceleration at q̈ = 0
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();    ///< origin acceleration at q̈ = 0, no gravity
  // Recursion scratch (accelerations with q̈, forces, composite inertias).
  Eigen::Vector3d alpha = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  double composite_mass = 0.0;
  Eigen::Vector3d composite_first_moment = Eigen::Vector3d::Zero();  ///< Σ m c, world
  Eigen::Matrix3d composite_inertia_origin = Eigen::Matrix3d::Zero(); ///< about the world origin
};

/// Four doubles (x, y, z, 0) on a 32-byte boundary: one 3-vector in one AVX
/// register, the layout of the vector kernels in rigid_body_dynamics.cpp.
struct alignas(32) Lanes4 {
  double v[4] = {0.0, 0.0, 0.0, 0.0};
};

/// A joint's constants for forward_kinematics and Newton–Euler, as Lanes4:
/// the body's rotation in its parent at q is R_ip Rot(a, q) = R_ip + sin q ·
/// R_ip K + (1 − cos q) · R_ip K² with K = [a]× (Rodrigues), so two constant
/// products replace a 3 × 3 product and the axis-angle matrix at every step.
/// Matrices are stored by columns.
struct PackedJoint {
  Lanes4 rotation_in_parent[3];  ///< R_ip
  Lanes4 rotation_k[3];          ///< R_ip K
  Lanes4 rotation_k2[3];         ///< R_ip K²
  Lanes4 axis_in_parent;         ///< R_ip a
  Lanes4 origin_in_parent;       ///< the joint origin in the parent frame (m)
  Lanes4 com_in_body;            ///< the centre of mass in the body frame (m)
  Lanes4 inertia[3];             ///< about the centre of mass, body axes (kg m²)
  Lanes4 inertia_diagonal;       ///< its diagonal
  bool inertia_is_diagonal = false;  ///< every product of inertia exactly zero
};

/// One body's kinematics from forward_kinematics (the BodyState fields of
/// the same names) and Newton–Euler's scratch, as Lanes4.
struct PackedBody {
  Lanes4 rotation[3];  ///< columns
  Lanes4 origin, axis, com, omega, velocity, alpha_bias, accel_bias;
  Lanes4 alpha, accel, force, moment;
};

/// A free base's state: the root link's pose in the world, the velocity of
/// its origin and its angular velocity (world axes).
struct BaseState {
  Pose pose;
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d omega_radps = Eigen::Vector3d::Zero();
};

/// Per-worker scratch for one model.
struct DynamicsWorkspace {
  explicit DynamicsWorkspace(const RobotModel& model);
  std::vector<PackedJoint> joints;  ///< constants of the model's joints
  std::vector<BodyState> bodies;
  std::vector<PackedBody> packed;  ///< `bodies` again, for the vector kernels
  std::vector<double> sin_q, cos_q;  ///< forward_kinematics' scratch
  Eigen::VectorXd q, qd;  ///< the state forward_kinematics last saw
  Pose base_pose;         ///< the model's base pose forward_kinematics last saw
  BodyState base;         ///< the free base (forward_kinematics_floating)
  /// The fixed base, the root bodies' parent in forward_kinematics and
  /// newton_euler: at rest (its velocities and accelerations stay zero), at
  /// the pose they copy into it. A member, not a local, so that a step does
  /// not construct and zero a BodyState twice.
  BodyState fixed_base;
  PackedBody packed_base;  ///< the root bodies' parent of the last pass, packed
  Eigen::Matrix<double, 6, Eigen::Dynamic> base_rows;        ///< mass_matrix_floating's scratch
  Eigen::Matrix<double, 3, Eigen::Dynamic> point_jacobian;   ///< the _floating kinematics' scratch
};

/// Poses, velocities and velocity-product accelerations of every body.
void forward_kinematics(const RobotModel& model, DynamicsWorkspace& ws,
                        const Eigen::VectorXd& q, const Eigen::VectorXd& qd);

/// M(q) into `mass` (dof × dof, already sized).
void mass_matrix(const RobotModel& model, DynamicsWorkspace& ws, Eigen::MatrixXd& mass);

/// f(q, q̇) into `bias` (dim dof, already sized); gravity in world coordinates (m/s²).
void bias_forces(const RobotModel& model, DynamicsWorkspace& ws, const Eigen::Vector3d& gravity_mps2,
                 Eigen::VectorXd& bias);

/// τ = M(q) q̈ + f(q, q̇) into `tau` (already sized).
void inverse_dynamics(const RobotModel& model, DynamicsWorkspace& ws, const Eigen::Vector3d& gravity_mps2,
                      const Eigen::VectorXd& qdd, Eigen::VectorXd& tau);

/// World position of a point on a body.
Eigen::Vector3d point_position(const DynamicsWorkspace& ws, const BodyPoint& point);

/// Position, velocity, 3 × dof Jacobian (already sized) and J̇ q̇ of a point.
void point_kinematics(const RobotModel& model, const DynamicsWorkspace& ws, const BodyPoint& point,
                      Eigen::Vector3d& position_m, Eigen::Vector3d& velocity_mps,
                      Eigen::Matrix<double, 3, Eigen::Dynamic>& jacobian, Eigen::Vector3d& jdot_qdot_mps2);
/// Position and velocity of a point: point_kinematics' values, bit for bit.
void point_motion(const RobotModel& model, const DynamicsWorkspace& ws, const BodyPoint& point,
                  Eigen::Vector3d& position_m, Eigen::Vector3d& velocity_mps);

/// Orientation (R = R_body · in_body), angular velocity, 3 × dof angular
/// Jacobian (already sized) and J̇_ω q̇ of a frame fixed on `body` (−1: the base).
void frame_orientation_kinematics(const RobotModel& model, const DynamicsWorkspace& ws, int body,
                                  const Eigen::Matrix3d& in_body, Eigen::Matrix3d& rotation,
                                  Eigen::Vector3d& angular_velocity_radps,
                                  Eigen::Matrix<double, 3, Eigen::Dynamic>& jacobian,
                                  Eigen::Vector3d& jdot_qdot_radps2);

/// The robot's centre of mass c = Σ m_k c_k / M over the base and every body
/// (M = total_mass_kg()), ċ, J_c = Σ_i m_i J_{c_i} / M over the moving bodies
/// (3 × dof, already sized) and J̇_c q̇. No allocation.
void center_of_mass_kinematics(const RobotModel& model, const DynamicsWorkspace& ws, Eigen::Vector3d& position_m,
                               Eigen::Vector3d& velocity_mps, Eigen::Matrix<double, 3, Eigen::Dynamic>& jacobian,
                               Eigen::Vector3d& jdot_qdot_mps2);

/// Kinetic plus gravitational potential energy (J), potential zero at the world origin.
double total_energy(const RobotModel& model, const DynamicsWorkspace& ws, const Eigen::Vector3d& gravity_mps2);

// --- Floating base. forward_kinematics_floating must run first; every other
// _floating routine reads its cache. Sizes: ν, ν̇, h, τ have dim 6 + dof; M is
// (6 + dof)²; Jacobians are 3 × (6 + dof). No allocation.

/// Poses, velocities and velocity-product accelerations with the base at `base`.
void forward_kinematics_floating(const RobotModel& model, DynamicsWorkspace& ws, const BaseState& base,
                                 const Eigen::VectorXd& q, const Eigen::VectorXd& qd);

/// M(q) of the free-floating tree: the base block is the whole robot's
/// spatial inertia about the base origin, (linear, angular) order.
void mass_matrix_floating(const RobotModel& model, DynamicsWorkspace& ws, Eigen::MatrixXd& mass);

/// h(q, ν) = RNEA(q, ν, 0): rows 0–2 the force, rows 3–5 the moment about the
/// base origin (world axes) the base would need, then the joint torques.
void bias_forces_floating(const RobotModel& model, DynamicsWorkspace& ws, const Eigen::Vector3d& gravity_mps2,
                          Eigen::VectorXd& bias);

/// M(q) ν̇ + h(q, ν) in one Newton–Euler pass.
void inverse_dynamics_floating(const RobotModel& model, DynamicsWorkspace& ws, const Eigen::Vector3d& gravity_mps2,
                               const Eigen::VectorXd& nu_dot, Eigen::VectorXd& tau);

/// A point's position, velocity, Jacobian [I, −[x − o_b]×, J_q] and J̇ ν.
void point_kinematics_floating(const RobotModel& model, DynamicsWorkspace& ws, const BodyPoint& point,
                               Eigen::Vector3d& position_m, Eigen::Vector3d& velocity_mps,
                               Eigen::Matrix<double, 3, Eigen::Dynamic>& jacobian, Eigen::Vector3d& jdot_nu_mps2);

/// A frame's orientation, angular velocity, Jacobian [0, I, J_ω] and J̇ ν.
void frame_orientation_kinematics_floating(const RobotModel& model, DynamicsWorkspace& ws, int body,
                                           const Eigen::Matrix3d& in_body, Eigen::Matrix3d& rotation,
                                           Eigen::Vector3d& angular_velocity_radps,
                                           Eigen::Matrix<double, 3, Eigen::Dynamic>& jacobian,
                                           Eigen::Vector3d& jdot_nu_radps2);

/// The centre of mass of base and bodies, ċ, its Jacobian and J̇ ν.
void center_of_mass_kinematics_floating(const RobotModel& model, DynamicsWorkspace& ws, Eigen::Vector3d& position_m,
                                        Eigen::Vector3d& velocity_mps,
                                        Eigen::Matrix<double, 3, Eigen::Dynamic>& jacobian,
                                        Eigen::Vector3d& jdot_nu_mps2);

/// Kinetic plus potential energy of base and bodies (J).
double total_energy_floating(const RobotModel& model, const DynamicsWorkspace& ws, const Eigen::Vector3d& gravity_mps2);

/// Total linear momentum (N s) and angular momentum about the world origin (N m s).
void momentum_floating(const RobotModel& model, const DynamicsWorkspace& ws, Eigen::Vector3d& linear_Ns,
                       Eigen::Vector3d& angular_Nms);

}  // namespace safeprio::engine
