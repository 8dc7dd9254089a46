// The recursive algorithms against closed forms and finite differences.
#include "safeprio/engine/model/rigid_body_dynamics.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include <cmath>

#include "engine/engine_test_support.hpp"

namespace safeprio::engine {
namespace {

using namespace test::pendulum;

TEST(RigidBodyDynamics, DoublePendulumMatchesClosedForm) {
  const RobotModel model = test::double_pendulum();
  ASSERT_EQ(model.dof(), 2);
  DynamicsWorkspace ws(model);
  Eigen::MatrixXd mass(2, 2);
  Eigen::VectorXd bias(2);
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = test::random_vector(rng, 2, 3.0);
    const Eigen::VectorXd qd = test::random_vector(rng, 2, 4.0);
    forward_kinematics(model, ws, q, qd);
    mass_matrix(model, ws, mass);
    bias_forces(model, ws, Eigen::Vector3d(0, 0, -kG), bias);
    const double c2 = std::cos(q[1]);
    const double h = kM2 * kL1 * kC2 * std::sin(q[1]);
    const double m11 = kI1 + kI2 + kM1 * kC1 * kC1 + kM2 * (kL1 * kL1 + kC2 * kC2 + 2 * kL1 * kC2 * c2);
    const double m12 = kI2 + kM2 * (kC2 * kC2 + kL1 * kC2 * c2);
    const double m22 = kI2 + kM2 * kC2 * kC2;
    const double g1 = (kM1 * kC1 + kM2 * kL1) * kG * std::cos(q[0]) + kM2 * kC2 * kG * std::cos(q[0] + q[1]);
    const double g2 = kM2 * kC2 * kG * std::cos(q[0] + q[1]);
    const double f1 = -h * (2 * qd[0] * qd[1] + qd[1] * qd[1]) + g1;
    const double f2 = h * qd[0] * qd[0] + g2;
    EXPECT_NEAR(mass(0, 0), m11, 1e-9);
    EXPECT_NEAR(mass(0, 1), m12, 1e-9);
    EXPECT_NEAR(mass(1, 0), m12, 1e-9);
    EXPECT_NEAR(mass(1, 1), m22, 1e-9);
    EXPECT_NEAR(bias[0], f1, 1e-9);
    EXPECT_NEAR(bias[1], f2, 1e-9);
    // The tip: world position from the planar chain.
    const Eigen::Vector3d tip = point_position(ws, model.point("tip"));
    EXPECT_NEAR(tip.x(), kL1 * std::cos(q[0]) + 0.4 * std::cos(q[0] + q[1]), 1e-12);
    EXPECT_NEAR(tip.z(), 1.0 + kL1 * std::sin(q[0]) + 0.4 * std::sin(q[0] + q[1]), 1e-12);
  }
}

class BranchyTree : public ::testing::Test {
 protected:
  RobotModel model = test::branchy_model();
  int n = model.dof();
  std::mt19937 rng{42};

  std::vector<BodyPoint> points() const {
    return {model.point("tool"), model.point("l4"), model.point("l2_plate"), BodyPoint{1, {0.03, -0.02, 0.05}}};
  }
};

TEST_F(BranchyTree, SupportsAreTheChainsToTheRoot) {
  for (int i = 0; i < n; ++i) {
    std::vector<int> walk;
    for (int j = i; j >= 0; j = model.body(j).parent) walk.push_back(j);
    EXPECT_EQ(model.supports(i), walk) << "body " << i;
  }
  // The tree branches: two bodies share a parent, so some chain skips an index.
  bool skips = false;
  for (int i = 0; i < n; ++i) skips = skips || static_cast<int>(model.supports(i).size()) != i + 1;
  EXPECT_TRUE(skips);
}

TEST_F(BranchyTree, JacobianMatchesFiniteDifferences) {
  ASSERT_EQ(n, 4);
  DynamicsWorkspace ws(model), probe(model);
  Eigen::Matrix<double, 3, Eigen::Dynamic> jacobian(3, n);
  Eigen::Vector3d x, v, a;
  const double step = 1e-6;
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = test::random_vector(rng, n, 1.0);
    const Eigen::VectorXd qd = test::random_vector(rng, n, 2.0);
    forward_kinematics(model, ws, q, qd);
    for (const BodyPoint& point : points()) {
      point_kinematics(model, ws, point, x, v, jacobian, a);
      for (int j = 0; j < n; ++j) {
        Eigen::VectorXd qp = q, qm = q;
        qp[j] += step;
        qm[j] -= step;
        forward_kinematics(model, probe, qp, qd);
        const Eigen::Vector3d xp = point_position(probe, point);
        forward_kinematics(model, probe, qm, qd);
        const Eigen::Vector3d xm = point_position(probe, point);
        EXPECT_LT((jacobian.col(j) - (xp - xm) / (2 * step)).norm(), 1e-6) << "joint " << j;
      }
      EXPECT_LT((v - jacobian * qd).norm(), 1e-12);
    }
  }
}

TEST_F(BranchyTree, JdotQdotMatchesFiniteDifferenceAlongTheMotion) {
  DynamicsWorkspace ws(model), probe(model);
  Eigen::Matrix<double, 3, Eigen::Dynamic> jacobian(3, n), jp(3, n), jm(3, n);
  Eigen::Vector3d x, v, jdqd, unused;
  const double step = 1e-6;
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = test::random_vector(rng, n, 1.0);
    const Eigen::VectorXd qd = test::random_vector(rng, n, 2.0);
    forward_kinematics(model, ws, q, qd);
    for (const BodyPoint& point : points()) {
      point_kinematics(model, ws, point, x, v, jacobian, jdqd);
      forward_kinematics(model, probe, q + step * qd, qd);
      point_kinematics(model, probe, point, x, v, jp, unused);
      forward_kinematics(model, probe, q - step * qd, qd);
      point_kinematics(model, probe, point, x, v, jm, unused);
      const Eigen::Vector3d expected = (jp - jm) / (2 * step) * qd;
      EXPECT_LT((jdqd - expected).norm(), 1e-5) << jdqd.transpose() << " vs " << expected.transpose();
    }
  }
}

TEST_F(BranchyTree, MassMatrixIsSymmetricPositiveDefiniteAndInvertible) {
  DynamicsWorkspace ws(model);
  Eigen::MatrixXd mass(n, n);
  for (int trial = 0; trial < 10; ++trial) {
    forward_kinematics(model, ws, test::random_vector(rng, n, 1.5), Eigen::VectorXd::Zero(n));
    mass_matrix(model, ws, mass);
    EXPECT_LT((mass - mass.transpose()).norm(), 1e-15);
    const Eigen::LLT<Eigen::MatrixXd> llt(mass);
    ASSERT_EQ(llt.info(), Eigen::Success);
    const Eigen::MatrixXd inverse = llt.solve(Eigen::MatrixXd::Identity(n, n));
    EXPECT_LT((mass * inverse - Eigen::MatrixXd::Identity(n, n)).cwiseAbs().maxCoeff(), 1e-10);
  }
}

// M is the Hessian of the kinetic energy in q̇: T = ½ q̇ᵀ M q̇ for every q̇,
// an independent check of the CRBA (it only uses body velocities).
TEST_F(BranchyTree, KineticEnergyIsHalfQdotMQdot) {
  DynamicsWorkspace ws(model);
  Eigen::MatrixXd mass(n, n);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = test::random_vector(rng, n, 1.5);
    const Eigen::VectorXd qd = test::random_vector(rng, n, 3.0);
    forward_kinematics(model, ws, q, qd);
    mass_matrix(model, ws, mass);
    const double kinetic = total_energy(model, ws, Eigen::Vector3d::Zero());
    EXPECT_NEAR(kinetic, 0.5 * qd.dot(mass * qd), 1e-12);
  }
}

// Lagrange: f(q, q̇) = Ṁ q̇ − ∂T/∂q + ∂V/∂q; with q̇ = 0 only gravity remains,
// and the gravity torque is the gradient of the potential energy.
TEST_F(BranchyTree, GravityTorqueIsThePotentialGradient) {
  DynamicsWorkspace ws(model), probe(model);
  Eigen::VectorXd bias(n);
  const Eigen::Vector3d gravity(0.3, -0.2, -9.81);
  const Eigen::VectorXd q = test::random_vector(rng, n, 1.0);
  forward_kinematics(model, ws, q, Eigen::VectorXd::Zero(n));
  bias_forces(model, ws, gravity, bias);
  for (int j = 0; j < n; ++j) {
    Eigen::VectorXd qp = q, qm = q;
    qp[j] += 1e-6;
    qm[j] -= 1e-6;
    forward_kinematics(model, probe, qp, Eigen::VectorXd::Zero(n));
    const double vp = total_energy(model, probe, gravity);
    forward_kinematics(model, probe, qm, Eigen::VectorXd::Zero(n));
    const double vm = total_energy(model, probe, gravity);
    EXPECT_NEAR(bias[j], (vp - vm) / 2e-6, 1e-7);
  }
}

TEST_F(BranchyTree, InverseDynamicsIsMassMatrixTimesAccelerationPlusBias) {
  DynamicsWorkspace ws(model);
  Eigen::MatrixXd mass(n, n);
  Eigen::VectorXd bias(n), tau(n);
  const Eigen::Vector3d gravity(0, 0, -9.81);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd qdd = test::random_vector(rng, n, 5.0);
    forward_kinematics(model, ws, test::random_vector(rng, n, 1.5), test::random_vector(rng, n, 3.0));
    mass_matrix(model, ws, mass);
    bias_forces(model, ws, gravity, bias);
    inverse_dynamics(model, ws, gravity, qdd, tau);
    EXPECT_LT((tau - (mass * qdd + bias)).norm(), 1e-12);
  }
}

}  // namespace
}  // namespace safeprio::engine
