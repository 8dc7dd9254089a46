#include "safeprio/control/task.hpp"

#include "control/planar_arm.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <stdexcept>

namespace safeprio::control {
namespace {

using testing::PlanarArm;

TEST(PlanarArmModel, JacobianAndJdotQdotMatchFiniteDifferences) {
  // The helper's closed forms are the reference for the other tests: check them.
  const PlanarArm arm;
  DynamicsView v, vp, vm;
  const double q1 = 0.4, q2 = -1.1, qd1 = 0.8, qd2 = -0.5, h = 1e-6;
  arm.fill(q1, q2, qd1, qd2, v);
  for (int j = 0; j < 2; ++j) {
    arm.fill(q1 + (j == 0 ? h : 0), q2 + (j == 1 ? h : 0), qd1, qd2, vp);
    arm.fill(q1 - (j == 0 ? h : 0), q2 - (j == 1 ? h : 0), qd1, qd2, vm);
    const Eigen::Vector3d column = (vp.frames[0].position_m - vm.frames[0].position_m) / (2 * h);
    EXPECT_LT((column - v.frames[0].jacobian.col(j)).norm(), 1e-8);
  }
  // d/dt (J q̇) at q̈ = 0 is J̇ q̇: differentiate along q(t) = q + t q̇.
  arm.fill(q1 + h * qd1, q2 + h * qd2, qd1, qd2, vp);
  arm.fill(q1 - h * qd1, q2 - h * qd2, qd1, qd2, vm);
  const Eigen::Vector3d jdqd = (vp.frames[0].velocity_mps - vm.frames[0].velocity_mps) / (2 * h);
  EXPECT_LT((jdqd - v.frames[0].jdot_qdot_mps2).norm(), 1e-7);
}

TEST(CartesianPositionTask, AIsJacobianAndBIsPdMinusJdotQdot) {
  const PlanarArm arm;
  DynamicsView view;
  arm.fill(0.3, 0.9, 0.2, -0.4, view);
  const Eigen::Vector3d target(0.5, 0.6, 0.0);
  CartesianPositionTask task("tip", 0, target, Eigen::Vector3d(70, 60, 50), Eigen::Vector3d(11, 12, 13));
  Eigen::MatrixXd A(3, 2);
  Eigen::VectorXd b(3);
  task.compute(view, A, b);
  EXPECT_EQ(A, view.frames[0].jacobian);
  const auto& f = view.frames[0];
  for (int k = 0; k < 3; ++k) {
    const double expected = std::array{70.0, 60.0, 50.0}[k] * (target(k) - f.position_m(k)) -
                            std::array{11.0, 12.0, 13.0}[k] * f.velocity_mps(k) - f.jdot_qdot_mps2(k);
    EXPECT_NEAR(b(k), expected, 1e-14);
  }
  Eigen::VectorXd e(3);
  task.error(view, e);
  EXPECT_EQ(e, target - f.position_m);
}

TEST(CartesianPositionTask, TrackingReferenceAddsFeedforward) {
  const PlanarArm arm;
  DynamicsView view;
  arm.fill(0.3, 0.9, 0.2, -0.4, view);
  CartesianPositionTask task("tip", 0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(4),
                             Eigen::Vector3d::Constant(3));
  Eigen::MatrixXd A(3, 2);
  Eigen::VectorXd b0(3), b1(3);
  task.compute(view, A, b0);
  task.set_reference(Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(-1, 0.5, 2));
  task.compute(view, A, b1);
  EXPECT_LT((b1 - b0 - (Eigen::Vector3d(-1, 0.5, 2) + 3 * Eigen::Vector3d(1, 2, 3))).norm(), 1e-13);
}

TEST(PostureTask, AIsIdentityAndBIsJointPd) {
  const PlanarArm arm;
  DynamicsView view;
  arm.fill(0.3, 0.9, 0.2, -0.4, view);
  PostureTask task("posture", Eigen::Vector2d(1.0, -1.0), Eigen::Vector2d(40, 20), Eigen::Vector2d(90, 60));
  Eigen::MatrixXd A(2, 2);
  Eigen::VectorXd b(2);
  task.compute(view, A, b);
  EXPECT_EQ(A, Eigen::Matrix2d::Identity());
  EXPECT_NEAR(b(0), 40 * (1.0 - 0.3) - 90 * 0.2, 1e-13);
  EXPECT_NEAR(b(1), 20 * (-1.0 - 0.9) - 60 * -0.4, 1e-13);
  EXPECT_TRUE(task.jacobian_is_identity());
}

TEST(Tasks, RejectBadGainsAndSizes) {
  EXPECT_THROW(CartesianPositionTask("t", 0, Eigen::Vector3d::Zero(), Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d::Zero()),
               std::invalid_argument);
  EXPECT_THROW(CartesianPositionTask("t", -1, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()),
               std::invalid_argument);
  EXPECT_THROW(PostureTask("p", Eigen::Vector2d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector2d::Zero()),
               std::invalid_argument);
}


TEST(RotationLog, IsTheRotationVectorOfAnAxisAngle) {
  EXPECT_EQ(rotation_log(Eigen::Matrix3d::Identity()), Eigen::Vector3d::Zero());
  const Eigen::Vector3d axis = Eigen::Vector3d(1, -2, 0.5).normalized();
  for (double angle : {1e-7, 0.3, 2.0, 3.1}) {
    const Eigen::Matrix3d r = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
    EXPECT_LT((rotation_log(r) - angle * axis).norm(), 1e-12) << angle;
    EXPECT_LT((rotation_log(r.transpose()) + angle * axis).norm(), 1e-12) << angle;
  }
}

TEST(CartesianOrientationTask, AIsAngularJacobianAndBIsPdOnTheRotationVector) {
  DynamicsView view(4, 0, 1);
  OrientationState& o = view.orientations[0];
  o.rotation = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  o.jacobian << 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12;
  view.qd << 0.1, -0.2, 0.3, 0.05;
  o.angular_velocity_radps = o.jacobian * view.qd;
  o.jdot_qdot_radps2 << 0.5, -0.25, 0.125;
  // Target: 0.4 rad about z further on, so e = (0, 0, 0.4) (world axes).
  const Eigen::Matrix3d target = Eigen::AngleAxisd(0.8, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const CartesianOrientationTask task("hand", 0, target, Eigen::Vector3d(10, 20, 30), Eigen::Vector3d(1, 2, 3));
  Eigen::MatrixXd a(3, 4);
  Eigen::VectorXd b(3), e(3);
  task.compute(view, a, b);
  task.error(view, e);
  EXPECT_EQ(a, Eigen::MatrixXd(o.jacobian));
  EXPECT_LT((e - Eigen::Vector3d(0, 0, 0.4)).norm(), 1e-15);
  const Eigen::Vector3d expected = Eigen::Vector3d(10, 20, 30).cwiseProduct(Eigen::Vector3d(0, 0, 0.4)) -
                                   Eigen::Vector3d(1, 2, 3).cwiseProduct(o.angular_velocity_radps) - o.jdot_qdot_radps2;
  EXPECT_LT((b - expected).norm(), 1e-14);
  EXPECT_THROW(CartesianOrientationTask("bad", 0, 2.0 * target, Eigen::Vector3d::Ones(), Eigen::Vector3d::Ones()),
               std::invalid_argument);
  EXPECT_THROW(CartesianOrientationTask("bad", 0, -target, Eigen::Vector3d::Ones(), Eigen::Vector3d::Ones()),
               std::invalid_argument);
}

TEST(CenterOfMassTask, AIsComJacobianAndBIsPdMinusJdotQdot) {
  DynamicsView view(3, 0, 0, true);
  FrameState& c = view.center_of_mass;
  c.position_m << 0.1, 0.2, 0.9;
  c.jacobian << 1, 0, 2, 0, 3, 0, 4, 0, 5;
  view.qd << 0.2, -0.1, 0.4;
  c.velocity_mps = c.jacobian * view.qd;
  c.jdot_qdot_mps2 << 0.01, 0.02, -0.03;
  const CenterOfMassTask task("com", Eigen::Vector3d(0, 0.25, 1.0), Eigen::Vector3d::Constant(40),
                              Eigen::Vector3d::Constant(90));
  Eigen::MatrixXd a(3, 3);
  Eigen::VectorXd b(3), e(3);
  task.compute(view, a, b);
  task.error(view, e);
  EXPECT_EQ(a, Eigen::MatrixXd(c.jacobian));
  EXPECT_LT((e - Eigen::Vector3d(-0.1, 0.05, 0.1)).norm(), 1e-15);
  EXPECT_LT((b - (40 * Eigen::Vector3d(-0.1, 0.05, 0.1) - 90 * c.velocity_mps - c.jdot_qdot_mps2)).norm(), 1e-13);
}

}  // namespace
}  // namespace safeprio::control
