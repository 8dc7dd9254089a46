// The whole-body iCub standing on its soles for 20 s under gravity
// compensation alone (every task off): ν̇* = ν̇_c, τ = (P Sᵀ)⁺ P (M ν̇_c + h).
// Nothing holds the joints but the contacts, so any velocity the contact
// solver leaves (a first-step jolt, creep) persists: the base's drift
// measures the contact model (docs/ENGINE.md "Floating base").
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

#include "engine/standing_support.hpp"

namespace safeprio::engine {
namespace {

TEST(FloatingStanding, StandsStillFor20sUnderGravityCompensationAlone) {
  test::Standing s;
  s.pd = false;
  const BaseState start = s.world.base();
  const Eigen::Vector3d right0 = point_position(s.world.kinematics(), s.model.point("r_sole_contact"));
  const Eigen::Vector3d left0 = point_position(s.world.kinematics(), s.model.point("l_sole_contact"));
  double drift_m = 0.0, drift_deg = 0.0, slip_m = 0.0, fastest = 0.0, least_normal = 1e9;
  for (int k = 0; k < 20000; ++k) {
    ASSERT_NO_FATAL_FAILURE(s.step());
    const BaseState& b = s.world.base();
    drift_m = std::max(drift_m, (b.pose.translation_m - start.pose.translation_m).norm());
    drift_deg = std::max(drift_deg,
                         Eigen::AngleAxisd(b.pose.rotation * start.pose.rotation.transpose()).angle() * 180.0 / M_PI);
    fastest = std::max(fastest, s.world.qd().cwiseAbs().maxCoeff());
    least_normal = std::min({least_normal, s.world.foot_wrench(s.right).normal_N, s.world.foot_wrench(s.left).normal_N});
    if (k % 100 == 99) {
      const DynamicsWorkspace& ws = s.world.kinematics();
      slip_m = std::max({slip_m, (point_position(ws, s.model.point("r_sole_contact")) - right0).head<2>().norm(),
                         (point_position(ws, s.model.point("l_sole_contact")) - left0).head<2>().norm()});
    }
  }
  RecordProperty("base_drift_m", std::to_string(drift_m));
  RecordProperty("base_drift_deg", std::to_string(drift_deg));
  // The bound: ≤ 1 mm and ≤ 0.1° over 20 s. Measured with 50
  // contact iterations: 1.4e-6 m, 1.0e-4°, the soles slipping 1.6e-5 m.
  EXPECT_LE(drift_m, 1e-3);
  EXPECT_LE(drift_deg, 0.1);
  EXPECT_LE(slip_m, 1e-4);
  // Both feet carry weight throughout (≈ m g / 2 = 162 N each).
  EXPECT_GT(least_normal, 100.0);
  // No start jolt: seated soles get their 4 corners on the first step. Soles
  // placed exactly on the ground lost two to round-off and the joints
  // started at 0.26 rad/s (measured 9.7e-4 rad/s seated).
  EXPECT_LT(fastest, 1e-2);
}

}  // namespace
}  // namespace safeprio::engine
