// The floating-base recursions (rigid_body_dynamics.hpp, _floating) against
// independent truth: M against the Jacobian sum Σ (J_vᵀ m J_v + J_ωᵀ I J_ω)
// over the base and every body; the dynamics M ν̇ + h = Sᵀ τ against
// Newton's and Euler's laws for the whole robot (the rate of the total
// momentum is the external force, m g, and its moment) and against the power
// balance dE/dt = τ · q̇, both rates by central differences along the motion.
#include "safeprio/engine/model/rigid_body_dynamics.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <random>

#include "engine/floating_support.hpp"

namespace safeprio::engine {
namespace {

// Σ over the base and the bodies of J_vᵀ m J_v + J_ωᵀ R I Rᵀ J_ω at the
// centre of mass of each, from the floating point and orientation Jacobians.
Eigen::MatrixXd jacobian_sum(const RobotModel& model, DynamicsWorkspace& ws) {
  const int n = model.dof();
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(6 + n, 6 + n);
  Eigen::Matrix<double, 3, Eigen::Dynamic> jv(3, 6 + n), jw(3, 6 + n);
  Eigen::Vector3d x, v, a, w;
  Eigen::Matrix3d rotation;
  for (int b = -1; b < n; ++b) {
    const MassProperties& mass = b < 0 ? model.base_mass() : model.body(b).mass;
    point_kinematics_floating(model, ws, BodyPoint{b, mass.com_m}, x, v, jv, a);
    frame_orientation_kinematics_floating(model, ws, b, Eigen::Matrix3d::Identity(), rotation, w, jw, a);
    const Eigen::Matrix3d inertia = rotation * mass.inertia_kgm2 * rotation.transpose();
    out += mass.mass_kg * jv.transpose() * jv + jw.transpose() * inertia * jw;
  }
  return out;
}

class FloatingBase : public ::testing::TestWithParam<int> {
 protected:
  RobotModel model = GetParam() == 0 ? test::branchy_with_base_mass() : test::icub_whole_body();
  int n = model.dof();
  std::mt19937 rng{11};

  Eigen::VectorXd random_q() { return test::random_vector(rng, n, 1.0); }
};

TEST_P(FloatingBase, MassMatrixIsTheJacobianSumAndPositiveDefinite) {
  DynamicsWorkspace ws(model);
  Eigen::MatrixXd mass(6 + n, 6 + n);
  for (int trial = 0; trial < 10; ++trial) {
    const BaseState base = test::random_base(rng, 1.0);
    forward_kinematics_floating(model, ws, base, random_q(), test::random_vector(rng, n, 1.0));
    mass_matrix_floating(model, ws, mass);
    const Eigen::MatrixXd truth = jacobian_sum(model, ws);
    EXPECT_LT((mass - truth).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + truth.cwiseAbs().maxCoeff()));
    EXPECT_EQ((mass - mass.transpose()).cwiseAbs().maxCoeff(), 0.0);
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(mass);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
    // The base block is the whole robot: m I and the total mass.
    EXPECT_NEAR(mass(0, 0), model.total_mass_kg(), 1e-12 * model.total_mass_kg());
    EXPECT_NEAR(mass(0, 1), 0.0, 1e-12);
  }
}

TEST_P(FloatingBase, InverseDynamicsIsMassMatrixTimesAccelerationPlusBias) {
  DynamicsWorkspace ws(model);
  Eigen::MatrixXd mass(6 + n, 6 + n);
  Eigen::VectorXd h(6 + n), tau(6 + n);
  const Eigen::Vector3d g(0.3, -0.2, -9.81);
  for (int trial = 0; trial < 10; ++trial) {
    forward_kinematics_floating(model, ws, test::random_base(rng, 1.0), random_q(), test::random_vector(rng, n, 2.0));
    const Eigen::VectorXd nu_dot = test::random_vector(rng, 6 + n, 3.0);
    mass_matrix_floating(model, ws, mass);
    bias_forces_floating(model, ws, g, h);
    inverse_dynamics_floating(model, ws, g, nu_dot, tau);
    const Eigen::VectorXd truth = mass * nu_dot + h;
    EXPECT_LT((tau - truth).cwiseAbs().maxCoeff(), 1e-10 * (1.0 + truth.cwiseAbs().maxCoeff()));
  }
}

// The forward dynamics ν̇ = M⁻¹ (Sᵀ τ − h), with gravity g and joint torques
// τ, must give: ṗ = m g, L̇ (about the world origin) = c × m g, and
// Ė = τ · q̇ (the potential in E accounts for gravity's power). Rates by
// central differences of the independently computed momentum and energy.
TEST_P(FloatingBase, ForwardDynamicsObeysNewtonEulerAndThePowerBalance) {
  DynamicsWorkspace ws(model);
  const double total = model.total_mass_kg();
  for (const bool gravity_on : {false, true}) {
    const Eigen::Vector3d g = gravity_on ? Eigen::Vector3d(0.0, 0.0, -9.81) : Eigen::Vector3d::Zero();
    for (int trial = 0; trial < 5; ++trial) {
      const BaseState base = test::random_base(rng, 1.0);
      const Eigen::VectorXd q = random_q(), qd = test::random_vector(rng, n, 1.0);
      const Eigen::VectorXd tau = gravity_on ? test::random_vector(rng, n, 2.0) : Eigen::VectorXd::Zero(n);
      const Eigen::VectorXd nu_dot = test::floating_forward_dynamics(model, ws, base, q, qd, tau, g);
      Eigen::Vector3d c, cd, a;
      Eigen::Matrix<double, 3, Eigen::Dynamic> jc(3, 6 + n);
      center_of_mass_kinematics_floating(model, ws, c, cd, jc, a);
      // Rates of momentum and energy along the motion.
      const double eps = 1e-6;
      Eigen::Vector3d p[2], l[2];
      double e[2];
      for (int side = 0; side < 2; ++side) {
        BaseState b;
        Eigen::VectorXd qs, qds;
        test::advance(base, q, qd, nu_dot, side == 0 ? -eps : eps, b, qs, qds);
        forward_kinematics_floating(model, ws, b, qs, qds);
        momentum_floating(model, ws, p[side], l[side]);
        e[side] = total_energy_floating(model, ws, g);
      }
      const Eigen::Vector3d p_dot = (p[1] - p[0]) / (2 * eps), l_dot = (l[1] - l[0]) / (2 * eps);
      const double e_dot = (e[1] - e[0]) / (2 * eps);
      const double scale = 1.0 + total * 10.0;
      EXPECT_LT((p_dot - total * g).norm(), 1e-6 * scale) << "gravity " << gravity_on;
      EXPECT_LT((l_dot - c.cross(total * g)).norm(), 1e-6 * scale) << "gravity " << gravity_on;
      EXPECT_NEAR(e_dot, tau.dot(qd), 1e-6 * scale) << "gravity " << gravity_on;
    }
  }
}

// The floating Jacobians against finite differences of the positions, and
// J̇ ν against the second difference along the motion (ν̇ = 0).
TEST_P(FloatingBase, JacobiansMatchFiniteDifferences) {
  DynamicsWorkspace ws(model);
  const BaseState base = test::random_base(rng, 1.0);
  const Eigen::VectorXd q = random_q(), qd = test::random_vector(rng, n, 1.0);
  const BodyPoint point{n - 1, Eigen::Vector3d(0.05, -0.02, 0.03)};
  Eigen::Vector3d x, v, jdnu, xs[3], unused_v, unused_a;
  Eigen::Matrix<double, 3, Eigen::Dynamic> j(3, 6 + n), unused_j(3, 6 + n);
  forward_kinematics_floating(model, ws, base, q, qd);
  point_kinematics_floating(model, ws, point, x, v, j, jdnu);
  Eigen::VectorXd nu(6 + n);
  nu << base.velocity_mps, base.omega_radps, qd;
  EXPECT_LT((j * nu - v).norm(), 1e-12 * (1.0 + v.norm()));
  const double eps = 1e-4;
  for (int side = 0; side < 3; ++side) {
    BaseState b;
    Eigen::VectorXd qs, qds;
    test::advance(base, q, qd, Eigen::VectorXd::Zero(6 + n), (side - 1) * eps, b, qs, qds);
    forward_kinematics_floating(model, ws, b, qs, qds);
    point_kinematics_floating(model, ws, point, xs[side], unused_v, unused_j, unused_a);
  }
  EXPECT_LT(((xs[2] - xs[0]) / (2 * eps) - v).norm(), 1e-7);
  // Along a base motion with constant ω (advance's exponential map) the
  // second difference is the acceleration at ν̇ = 0, which J̇ ν is.
  EXPECT_LT(((xs[2] - 2 * xs[1] + xs[0]) / (eps * eps) - jdnu).norm(), 1e-4);
}

INSTANTIATE_TEST_SUITE_P(Models, FloatingBase, ::testing::Values(0, 1),
                         [](const ::testing::TestParamInfo<int>& param_info) { return param_info.param == 0 ? "BranchyTree" : "IcubWholeBody"; });

}  // namespace
}  // namespace safeprio::engine
