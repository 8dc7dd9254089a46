// Shared checks of the authored iCub models (upper body, whole body) against
// the full iCub v2.5 description and under Bullet.
#pragma once

#include "safeprio/engine/model/rigid_body_dynamics.hpp"
#include "safeprio/engine/model/robot_model.hpp"
#include "safeprio/engine/model/urdf_loader.hpp"
#include "safeprio/engine/sim/sim_world.hpp"

#include <gtest/gtest.h>

#include <Eigen/Core>

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "engine/engine_test_support.hpp"

namespace safeprio::engine::test {

/// The upper body's 17 joints in the authored models' order: torso pitch,
/// roll and yaw, then the right arm's seven and the left arm's.
inline std::vector<std::string> upper_body_joints() {
  std::vector<std::string> out{"torso_pitch", "torso_roll", "torso_yaw"};
  for (const char* side : {"r_", "l_"})
    for (const char* j :
         {"shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_prosup", "wrist_pitch", "wrist_yaw"})
      out.push_back(std::string(side) + j);
  return out;
}

/// `urdf` loaded with exactly `joints` actuated (every other joint locked at 0).
inline RobotModel load_with_joints(const std::string& urdf, const std::vector<std::string>& joints,
                                   bool collision = true) {
  LoadOptions options;
  options.actuated_joints = joints;
  options.load_collision = collision;
  return load_urdf(urdf, options);
}

/// q uniform within every joint's position limits.
inline Eigen::VectorXd random_in_limits(const RobotModel& model, std::mt19937& rng) {
  Eigen::VectorXd q(model.dof());
  for (int i = 0; i < model.dof(); ++i) {
    const auto& l = model.body(i).limits;
    q[i] = std::uniform_real_distribution<double>(l.lower, l.upper)(rng);
  }
  return q;
}

/// The worst differences between two models of one robot (same joints).
struct ModelAgreement {
  double worst_position_m = 0.0, worst_m = 0.0, worst_f = 0.0, max_m = 0.0, max_f = 0.0;
};

/// Frame positions, M(q) and f(q, q̇) (gravity −9.81 z) of `a` and `b` at
/// `trials` configurations (q uniform in `b`'s limits, q̇ uniform in ±1).
inline ModelAgreement compare_models(const RobotModel& a, const RobotModel& b, const std::vector<std::string>& frames,
                                     unsigned seed, int trials = 20) {
  const int n = b.dof();
  DynamicsWorkspace ws_a(a), ws_b(b);
  const Eigen::Vector3d g(0, 0, -9.81);
  Eigen::MatrixXd m_a(n, n), m_b(n, n);
  Eigen::VectorXd f_a(n), f_b(n);
  std::mt19937 rng(seed);
  ModelAgreement out;
  for (int trial = 0; trial < trials; ++trial) {
    const Eigen::VectorXd q = random_in_limits(b, rng);
    const Eigen::VectorXd qd = random_vector(rng, n, 1.0);
    forward_kinematics(a, ws_a, q, qd);
    forward_kinematics(b, ws_b, q, qd);
    for (const std::string& frame : frames)
      out.worst_position_m = std::max(
          out.worst_position_m, (point_position(ws_a, a.point(frame)) - point_position(ws_b, b.point(frame))).norm());
    mass_matrix(a, ws_a, m_a);
    mass_matrix(b, ws_b, m_b);
    bias_forces(a, ws_a, g, f_a);
    bias_forces(b, ws_b, g, f_b);
    out.worst_m = std::max(out.worst_m, (m_a - m_b).cwiseAbs().maxCoeff());
    out.worst_f = std::max(out.worst_f, (f_a - f_b).cwiseAbs().maxCoeff());
    out.max_m = std::max(out.max_m, m_a.cwiseAbs().maxCoeff());
    out.max_f = std::max(out.max_f, f_a.cwiseAbs().maxCoeff());
  }
  return out;
}

/// Bullet, driven by the engine's own bias forces for 1 s, holds the robot
/// still at q0 (so the two dynamics agree), and without them it falls.
inline void expect_gravity_compensation_holds(const RobotModel& model, const Eigen::VectorXd& q0) {
  SimWorld world(model);
  auto view = world.make_view();
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.dof());
  world.reset(q0, zero);
  for (int k = 0; k < 1000; ++k) {
    world.update_view(view);
    world.step(view.bias);
  }
  EXPECT_LT((world.q() - q0).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT(world.qd().cwiseAbs().maxCoeff(), 1e-6);
  world.reset(q0, zero);
  for (int k = 0; k < 1000; ++k) world.step(zero);
  EXPECT_GT((world.q() - q0).cwiseAbs().maxCoeff(), 0.1);
}

}  // namespace safeprio::engine::test
