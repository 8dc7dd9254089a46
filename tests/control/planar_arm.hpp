// A two-link planar arm with point masses at the link ends, moving in the
// world x-y plane with gravity along −y: closed-form M, f, end-effector
// position, Jacobian and J̇q̇ (textbook expressions), to check the controller
// against hand-derived numbers.
#pragma once

#include "safeprio/control/dynamics_view.hpp"

#include <cmath>

namespace safeprio::control::testing {

struct PlanarArm {
  double l1_m = 0.7, l2_m = 0.5, m1_kg = 2.0, m2_kg = 1.3, g_mps2 = 9.81;

  /// Fills view (dof 2, one frame: the tip) for q, q̇.
  void fill(double q1, double q2, double qd1, double qd2, DynamicsView& view) const {
    view.resize(2, 1);
    view.q << q1, q2;
    view.qd << qd1, qd2;
    const double c1 = std::cos(q1), s1 = std::sin(q1), c2 = std::cos(q2), s2 = std::sin(q2);
    const double c12 = std::cos(q1 + q2), s12 = std::sin(q1 + q2);
    const double m11 = (m1_kg + m2_kg) * l1_m * l1_m + m2_kg * l2_m * l2_m + 2 * m2_kg * l1_m * l2_m * c2;
    const double m12 = m2_kg * l2_m * l2_m + m2_kg * l1_m * l2_m * c2;
    view.mass_matrix << m11, m12, m12, m2_kg * l2_m * l2_m;
    const double h = m2_kg * l1_m * l2_m * s2;
    view.bias << -h * (2 * qd1 * qd2 + qd2 * qd2) + (m1_kg + m2_kg) * g_mps2 * l1_m * c1 + m2_kg * g_mps2 * l2_m * c12,
        h * qd1 * qd1 + m2_kg * g_mps2 * l2_m * c12;
    FrameState& tip = view.frames[0];
    tip.position_m << l1_m * c1 + l2_m * c12, l1_m * s1 + l2_m * s12, 0.0;
    tip.jacobian << -l1_m * s1 - l2_m * s12, -l2_m * s12, l1_m * c1 + l2_m * c12, l2_m * c12, 0.0, 0.0;
    tip.velocity_mps = tip.jacobian * view.qd;
    const double w12 = qd1 + qd2;
    tip.jdot_qdot_mps2 << -l1_m * c1 * qd1 * qd1 - l2_m * c12 * w12 * w12,
        -l1_m * s1 * qd1 * qd1 - l2_m * s12 * w12 * w12, 0.0;
  }
};

}  // namespace safeprio::control::testing
