// The KUKA LWR4+ asset against docs/PAPER.md §5: kinematics, limits, gravity compensation.
#include "safeprio/engine/sim/sim_world.hpp"
#include "safeprio/engine/model/urdf_loader.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>

#include "engine/engine_test_support.hpp"

namespace safeprio::engine {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Standard DH (a = 0), written out independently of the URDF generator.
Eigen::Vector3d dh_origin(const Eigen::VectorXd& q, int frame) {
  const double d[7] = {0.31, 0.0, 0.40, 0.0, 0.39, 0.0, 0.1518};
  const double alpha[7] = {-M_PI / 2, M_PI / 2, -M_PI / 2, M_PI / 2, -M_PI / 2, M_PI / 2, 0.0};
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int i = 0; i < frame; ++i) {
    t = t * Eigen::AngleAxisd(q[i], Eigen::Vector3d::UnitZ()) * Eigen::Translation3d(0, 0, d[i]) *
        Eigen::AngleAxisd(alpha[i], Eigen::Vector3d::UnitX());
  }
  return t.translation();
}

Eigen::VectorXd start_pose() {
  Eigen::VectorXd q(7);
  q << 0, 90, 0, -90, 0, 90, 0;
  return q * kDeg;
}

TEST(Lwr, SevenJointsWithTheDatasheetLimits) {
  const RobotModel model = load_urdf(test::lwr_urdf());
  ASSERT_EQ(model.dof(), 7);
  const double limit_deg[7] = {170, 120, 170, 120, 170, 120, 170};
  const double velocity_deg_s[7] = {110, 110, 128, 128, 204, 184, 184};
  const double effort[7] = {176, 176, 100, 100, 100, 38, 38};
  const double mass[7] = {2.7, 2.7, 2.7, 2.7, 1.7, 1.6, 0.3};
  for (int i = 0; i < 7; ++i) {
    const Body& b = model.body(i);
    EXPECT_NEAR(b.limits.upper, limit_deg[i] * kDeg, 1e-12);
    EXPECT_NEAR(b.limits.lower, -limit_deg[i] * kDeg, 1e-12);
    EXPECT_NEAR(b.limits.velocity, velocity_deg_s[i] * kDeg, 1e-12);
    EXPECT_EQ(b.limits.effort, effort[i]);
    EXPECT_EQ(b.mass.mass_kg, mass[i]);
    EXPECT_EQ(b.shapes.size(), 1u);
  }
}

TEST(Lwr, FramesFollowTheAuthorsDhModel) {
  const RobotModel model = load_urdf(test::lwr_urdf());
  DynamicsWorkspace ws(model);
  std::mt19937 rng(17);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = trial == 0 ? start_pose() : test::random_vector(rng, 7, 2.0);
    forward_kinematics(model, ws, q, Eigen::VectorXd::Zero(7));
    for (int frame = 1; frame <= 7; ++frame) {
      const Eigen::Vector3d x = point_position(ws, model.point("dh_frame_" + std::to_string(frame)));
      EXPECT_LT((x - dh_origin(q, frame)).norm(), 1e-12) << "frame " << frame;
    }
    if (trial == 0) {
      EXPECT_LT((point_position(ws, model.point("ee")) - Eigen::Vector3d(0.5518, 0, 0.70)).norm(), 1e-12);
      EXPECT_LT((point_position(ws, model.point("dh_frame_4")) - Eigen::Vector3d(0.40, 0, 0.31)).norm(), 1e-12);
    }
  }
}

TEST(Lwr, GravityCompensationHoldsTheArmStill) {
  const RobotModel model = load_urdf(test::lwr_urdf());
  SimWorld world(model);
  auto view = world.make_view();
  for (const Eigen::VectorXd& q0 : {start_pose(), Eigen::VectorXd(Eigen::VectorXd::LinSpaced(7, -1.0, 1.2))}) {
    world.reset(q0, Eigen::VectorXd::Zero(7));
    for (int k = 0; k < 1000; ++k) {
      world.update_view(view);
      world.step(view.bias);
    }
    EXPECT_LT((world.q() - q0).cwiseAbs().maxCoeff(), 1e-6);
    // Without compensation the arm falls by far more.
    world.reset(q0, Eigen::VectorXd::Zero(7));
    for (int k = 0; k < 1000; ++k) world.step(Eigen::VectorXd::Zero(7));
    EXPECT_GT((world.q() - q0).cwiseAbs().maxCoeff(), 0.1);
  }
}

}  // namespace
}  // namespace safeprio::engine
