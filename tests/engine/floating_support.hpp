// Shared by the floating-base tests of engine/model and engine/sim: the
// whole-body iCub and small helpers on free-base states.
#pragma once

#include "safeprio/engine/model/rigid_body_dynamics.hpp"
#include "safeprio/engine/model/urdf_loader.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <random>
#include <string>

#include "engine/engine_test_support.hpp"

namespace safeprio::engine::test {

inline std::string icub_whole_body_urdf() { return std::string(SAFEPRIO_SOURCE_DIR) + "/assets/robots/icub/icub.urdf"; }

/// Every movable joint of assets/robots/icub (29, depth-first order).
inline RobotModel icub_whole_body(bool collision = false) {
  LoadOptions options;
  options.load_collision = collision;
  return load_urdf(icub_whole_body_urdf(), options);
}

/// The branchy tree (engine_test_support.hpp) with a massive, off-centre
/// base: a free base without mass would leave M singular (turning the base
/// about j1's axis would be the same motion as q̇_1).
inline RobotModel branchy_with_base_mass() {
  std::string urdf = kBranchyUrdf;
  const std::string bare = "<link name=\"base\"/>";
  urdf.replace(urdf.find(bare), bare.size(),
               "<link name=\"base\"><inertial><origin xyz=\"0.02 -0.01 0.05\" rpy=\"0.3 0.1 0\"/>"
               "<mass value=\"3.0\"/><inertia ixx=\"0.02\" ixy=\"0.001\" ixz=\"0\" iyy=\"0.03\" iyz=\"0\" "
               "izz=\"0.025\"/></inertial></link>");
  LoadOptions options;
  options.actuated_joints = {"j1", "j2", "j3", "j4"};
  options.locked_positions = {{"j5", 0.4}};
  return load_urdf(write_file("branchy_massive_base.urdf", urdf), options);
}

/// A random free-base state: position in ±1 m, a random orientation, twist in ±scale.
inline BaseState random_base(std::mt19937& rng, double scale) {
  BaseState base;
  const Eigen::Vector4d c = random_vector(rng, 4, 1.0);
  base.pose.rotation = Eigen::Quaterniond(c[3], c[0], c[1], c[2]).normalized().toRotationMatrix();
  base.pose.translation_m = random_vector(rng, 3, 1.0);
  base.velocity_mps = random_vector(rng, 3, scale);
  base.omega_radps = random_vector(rng, 3, scale);
  return base;
}

/// ν̇ = M⁻¹ (Sᵀ τ − h) at (base, q, q̇) by the engine's recursions (leaves
/// `ws` at that state).
inline Eigen::VectorXd floating_forward_dynamics(const RobotModel& model, DynamicsWorkspace& ws, const BaseState& base,
                                                 const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                                                 const Eigen::VectorXd& tau, const Eigen::Vector3d& gravity) {
  const int n = model.dof();
  Eigen::MatrixXd mass(6 + n, 6 + n);
  Eigen::VectorXd h(6 + n);
  forward_kinematics_floating(model, ws, base, q, qd);
  mass_matrix_floating(model, ws, mass);
  bias_forces_floating(model, ws, gravity, h);
  Eigen::VectorXd generalized = -h;
  generalized.tail(n) += tau;
  return mass.llt().solve(generalized);
}

/// The state after moving for time ε along (ν, ν̇) to first order: the base
/// position by ε v, its orientation by exp(ε [ω]×) (world axes), the joints
/// by ε q̇, and the velocities by ε ν̇.
inline void advance(const BaseState& base, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                    const Eigen::VectorXd& nu_dot, double eps, BaseState& base_out, Eigen::VectorXd& q_out,
                    Eigen::VectorXd& qd_out) {
  const int n = static_cast<int>(q.size());
  base_out.pose.translation_m = base.pose.translation_m + eps * base.velocity_mps;
  const Eigen::Vector3d w = eps * base.omega_radps;
  const Eigen::Matrix3d turn =
      w.norm() > 0.0 ? Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() : Eigen::Matrix3d::Identity();
  base_out.pose.rotation = turn * base.pose.rotation;
  base_out.velocity_mps = base.velocity_mps + eps * nu_dot.head<3>();
  base_out.omega_radps = base.omega_radps + eps * nu_dot.segment<3>(3);
  q_out = q + eps * qd;
  qd_out = qd + eps * nu_dot.tail(n);
}

}  // namespace safeprio::engine::test
