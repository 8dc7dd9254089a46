// Shared by the floating-world tests: the whole-body iCub standing on a
// ground with both soles, held by the contact-consistent torque.
#pragma once

#include "safeprio/control/projected_inverse_dynamics.hpp"
#include "safeprio/engine/sim/sim_world.hpp"

#include <gtest/gtest.h>

#include "engine/floating_support.hpp"

namespace safeprio::engine::test {

inline WorldOptions floating_options(double dt_s, const Eigen::Vector3d& gravity) {
  WorldOptions options;
  options.floating_base = true;
  options.dt_s = dt_s;
  options.gravity_mps2 = gravity;
  return options;
}

// The iCub's sole plates (assets/robots/icub/README.md): 0.1989 × 0.098 ×
// 0.0105 m, lower face centred on r_sole_contact / l_sole_contact.
inline const Eigen::Vector3d kSoleHalfExtents(0.1989 / 2, 0.098 / 2, 0.0105 / 2);

// The iCub standing on the ground with both soles flat, every joint at 0,
// seated by SimWorld::seat_on_ground, held by the contact-consistent torque
// τ = (P Sᵀ)⁺ P (M ν̇* + h) with ν̇* = ν̇_c + N_c y (y: a joint-space PD,
// ω = 10 rad/s, ζ = 1, on the joint block; `pd` false: ν̇* = ν̇_c alone,
// gravity compensation).
struct Standing {
  RobotModel model = icub_whole_body();
  int n = model.dof();
  SimWorld world;
  int right = -1, left = -1;
  Eigen::VectorXd q0 = Eigen::VectorXd::Zero(n);
  control::ProjectedInverseDynamics controller{n, 12};
  Eigen::MatrixXd mass{6 + n, 6 + n}, jc{12, 6 + n};
  Eigen::VectorXd bias{6 + n}, jdot_nu{12}, nu_dot{6 + n}, tau{n};
  bool pd = true;

  explicit Standing(WorldOptions options = floating_options(1e-3, Eigen::Vector3d(0, 0, -9.81)))
      : world(model, options) {
    world.add_ground(1.0);
    right = world.add_foot("r_sole_contact", kSoleHalfExtents);
    left = world.add_foot("l_sole_contact", kSoleHalfExtents);
    world.reset(world.seat_on_ground(Pose{}, q0), q0, q0);
  }
  void step() {
    world.floating_dynamics(mass, bias, jc, jdot_nu);
    ASSERT_TRUE(controller.set_contacts(jc, jdot_nu));
    nu_dot = controller.constraint_acceleration();
    if (pd) {
      Eigen::VectorXd y = Eigen::VectorXd::Zero(6 + n);
      y.tail(n) = 100.0 * (q0 - world.q()) - 20.0 * world.qd();
      nu_dot += controller.projector() * y;
    }
    ASSERT_TRUE(controller.torques(mass, bias, nu_dot, tau));
    world.step(tau);
  }
};

}  // namespace safeprio::engine::test
