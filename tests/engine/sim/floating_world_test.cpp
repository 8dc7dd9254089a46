// A SimWorld with a free base (WorldOptions::floating_base): Bullet's free
// multibody against the engine's own floating-base dynamics, the base state
// round trip, momentum in zero gravity, and the whole-body iCub standing on
// a ground with friction: the feet's measured wrenches carry its weight
// and their centre of pressure is the CoM's ground projection.
#include "safeprio/engine/sim/sim_world.hpp"

#include <gtest/gtest.h>

#include <Eigen/SVD>

#include <cmath>
#include <algorithm>
#include <random>
#include <string>

#include "engine/standing_support.hpp"

namespace safeprio::engine {
namespace {

Eigen::VectorXd nu_of(const BaseState& base, const Eigen::VectorXd& qd) {
  Eigen::VectorXd nu(6 + qd.size());
  nu << base.velocity_mps, base.omega_radps, qd;
  return nu;
}

TEST(FloatingWorld, BaseStateRoundTripsThroughBullet) {
  const RobotModel model = test::icub_whole_body();
  SimWorld world(model, test::floating_options(1e-3, Eigen::Vector3d(0, 0, -9.81)));
  std::mt19937 rng(3);
  const BaseState base = test::random_base(rng, 1.0);
  const Eigen::VectorXd q = test::random_vector(rng, model.dof(), 0.5), qd = test::random_vector(rng, model.dof(), 1.0);
  world.reset(base, q, qd);
  EXPECT_LT((world.base().pose.rotation - base.pose.rotation).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT((world.base().pose.translation_m - base.pose.translation_m).norm(), 1e-14);
  EXPECT_LT((world.base().velocity_mps - base.velocity_mps).norm(), 1e-14);
  EXPECT_LT((world.base().omega_radps - base.omega_radps).norm(), 1e-14);
  EXPECT_EQ(world.q(), q);
  // A fixed-base world has no base state to set.
  SimWorld fixed(model);
  EXPECT_THROW(fixed.reset(base, q, qd), std::invalid_argument);
  EXPECT_THROW(fixed.add_ground(1.0), std::invalid_argument);
}

// Bullet's acceleration of the free tree (one step of dt = 1 µs, no contact)
// is the engine's ν̇ = M⁻¹ (Sᵀ τ − h), up to the O(dt) of reading the base
// velocity at the stepped pose.
TEST(FloatingWorld, BulletsAccelerationIsTheEnginesForwardDynamics) {
  const RobotModel model = test::icub_whole_body();
  const int n = model.dof();
  const Eigen::Vector3d g(0, 0, -9.81);
  const double dt = 1e-6;
  SimWorld world(model, test::floating_options(dt, g));
  DynamicsWorkspace ws(model);
  std::mt19937 rng(8);
  for (int trial = 0; trial < 10; ++trial) {
    const BaseState base = test::random_base(rng, 1.0);
    const Eigen::VectorXd q = test::random_vector(rng, n, 1.0), qd = test::random_vector(rng, n, 1.0);
    const Eigen::VectorXd tau = test::random_vector(rng, n, 3.0);
    const Eigen::VectorXd expected = test::floating_forward_dynamics(model, ws, base, q, qd, tau, g);
    world.reset(base, q, qd);
    world.step(tau);
    const Eigen::VectorXd measured = (nu_of(world.base(), world.qd()) - nu_of(base, qd)) / dt;
    EXPECT_LT((measured - expected).cwiseAbs().maxCoeff(), 1e-4 * (1.0 + expected.cwiseAbs().maxCoeff()))
        << "trial " << trial << "\nBullet " << measured.head(8).transpose() << "\nengine "
        << expected.head(8).transpose();
  }
}

// Zero gravity, no torque: the total momentum stays what it was (Bullet's
// semi-implicit step conserves it to O(dt) per unit time; at dt = 0.1 ms
// over 0.2 s that is ≤ 1e-4 of the initial value here).
TEST(FloatingWorld, FreeFloatingInZeroGravityKeepsMomentum) {
  const RobotModel model = test::icub_whole_body();
  const int n = model.dof();
  SimWorld world(model, test::floating_options(1e-4, Eigen::Vector3d::Zero()));
  std::mt19937 rng(21);
  BaseState base = test::random_base(rng, 0.5);
  world.reset(base, test::random_vector(rng, n, 0.5), test::random_vector(rng, n, 0.5));
  Eigen::Vector3d p0, l0, p, l;
  momentum_floating(model, world.kinematics(), p0, l0);
  ASSERT_GT(p0.norm(), 0.1);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  double worst_p = 0.0, worst_l = 0.0;
  for (int k = 0; k < 2000; ++k) {
    world.step(zero);
    momentum_floating(model, world.kinematics(), p, l);
    worst_p = std::max(worst_p, (p - p0).norm());
    worst_l = std::max(worst_l, (l - l0).norm());
  }
  EXPECT_LT(worst_p, 1e-4 * p0.norm()) << "linear momentum " << p0.transpose();
  EXPECT_LT(worst_l, 1e-4 * l0.norm()) << "angular momentum " << l0.transpose();
  // The same motion without the base's freedom would not conserve it: the
  // test sees the base move.
  EXPECT_GT((world.base().pose.translation_m - base.pose.translation_m).norm(), 1e-3);
}

TEST(FloatingWorld, AtRestTheFeetCarryTheWeightAndTheCopIsTheComProjection) {
  test::Standing s;
  for (int k = 0; k < 3000; ++k) ASSERT_NO_FATAL_FAILURE(s.step());  // settle
  const double weight = s.model.total_mass_kg() * 9.81;
  double worst_force = 0.0, worst_cop = 0.0, worst_tangential = 0.0;
  for (int k = 0; k < 500; ++k) {
    ASSERT_NO_FATAL_FAILURE(s.step());
    const ContactWrench& r = s.world.foot_wrench(s.right);
    const ContactWrench& l = s.world.foot_wrench(s.left);
    ASSERT_GT(r.normal_N, 0.0);
    ASSERT_GT(l.normal_N, 0.0);
    const double total = r.normal_N + l.normal_N;
    worst_force = std::max(worst_force, std::abs(total - weight) / weight);
    worst_tangential = std::max(worst_tangential, (r.force_N + l.force_N).head<2>().norm());
    const Eigen::Vector3d cop = (r.normal_N * r.cop_world_m + l.normal_N * l.cop_world_m) / total;
    Eigen::Vector3d c, cd, a;
    Eigen::Matrix<double, 3, Eigen::Dynamic> jc(3, 6 + s.model.dof());
    DynamicsWorkspace ws = s.world.kinematics();
    center_of_mass_kinematics_floating(s.model, ws, c, cd, jc, a);
    worst_cop = std::max(worst_cop, (cop - c).head<2>().norm());
  }
  EXPECT_LT(worst_force, 1e-6);
  EXPECT_LT(worst_tangential, 1e-6 * weight);
  // Measured 1.2e-6 m with 50 contact iterations (8e-5 m with Bullet's 10):
  // the contact solver's residual lets the robot creep at ~1e-6 m/s, and a
  // moving robot's CoP is off its CoM projection by L̇ / (m g).
  EXPECT_LT(worst_cop, 2e-6);
}

// The contact-consistent torque on the standing iCub at a random moving
// state: ν̇_c keeps the feet (J_c ν̇_c + J̇_c ν = 0), the torques and the
// wrench λ they leave to the feet satisfy the dynamics M ν̇* + h = Sᵀ τ + J_cᵀ λ
// for ν̇* = ν̇_c + N_c z, and a blended ν̇* stays contact-consistent.
TEST(FloatingWorld, ProjectedInverseDynamicsSatisfiesTheConstrainedDynamics) {
  test::Standing s;
  std::mt19937 rng(4);
  const int n = s.n;
  BaseState base = s.world.base();
  base.velocity_mps = test::random_vector(rng, 3, 0.2);
  base.omega_radps = test::random_vector(rng, 3, 0.2);
  s.world.reset(base, test::random_vector(rng, n, 0.3), test::random_vector(rng, n, 0.5));
  s.world.floating_dynamics(s.mass, s.bias, s.jc, s.jdot_nu);
  ASSERT_TRUE(s.controller.set_contacts(s.jc, s.jdot_nu));
  const Eigen::VectorXd& nu_dot_c = s.controller.constraint_acceleration();
  EXPECT_LT((s.jc * nu_dot_c + s.jdot_nu).norm(), 1e-10 * (1.0 + s.jdot_nu.norm()));
  const Eigen::VectorXd nu_dot = nu_dot_c + s.controller.projector() * test::random_vector(rng, 6 + n, 2.0);
  EXPECT_LT((s.jc * nu_dot + s.jdot_nu).norm(), 1e-9 * (1.0 + s.jdot_nu.norm()));
  ASSERT_TRUE(s.controller.torques(s.mass, s.bias, nu_dot, s.tau));
  Eigen::VectorXd generalized = s.jc.transpose() * s.controller.contact_wrench();
  generalized.tail(n) += s.tau;
  const Eigen::VectorXd lhs = s.mass * nu_dot + s.bias;
  EXPECT_LT((lhs - generalized).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + lhs.cwiseAbs().maxCoeff()));
  // τ is the minimum-norm solution (P Sᵀ)⁺ P b, here by an SVD of P Sᵀ.
  Eigen::MatrixXd pst = s.controller.projector().rightCols(n);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(pst, Eigen::ComputeThinU | Eigen::ComputeThinV);
  svd.setThreshold(1e-9);
  EXPECT_EQ(svd.rank(), 6 + n - 12);
  const Eigen::VectorXd tau_svd = svd.solve(s.controller.projector() * lhs);
  EXPECT_LT((s.tau - tau_svd).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + tau_svd.cwiseAbs().maxCoeff()));
  // The base rows carry no torque: the base is driven through the feet only.
  EXPECT_LT((lhs.head<6>() - (s.jc.transpose() * s.controller.contact_wrench()).head<6>()).norm(),
            1e-9 * (1.0 + lhs.norm()));
}

}  // namespace
}  // namespace safeprio::engine

namespace safeprio::engine {
namespace {

// seat_on_ground puts the lowest sole corner kSeatDepth_m below the ground,
// whatever the legs' posture, and Bullet's box–box detector then finds
// every corner of a flat sole on the first step.
TEST(FloatingWorld, SeatedSolesTouchWithAllFourCornersOnTheFirstStep) {
  test::Standing s;
  s.world.step(Eigen::VectorXd::Zero(s.n));
  EXPECT_EQ(s.world.foot_wrench(s.right).points, 4);
  EXPECT_EQ(s.world.foot_wrench(s.left).points, 4);
  // A bent posture, the ground raised: the lowest corner is the seat depth below it.
  SimWorld world(s.model, test::floating_options(1e-3, Eigen::Vector3d(0, 0, -9.81)));
  world.add_ground(1.0, 0.25);
  const int right = world.add_foot("r_sole_contact", test::kSoleHalfExtents);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(s.n);
  q[s.model.joint_index("r_ankle_pitch")] = 0.3;
  q[s.model.joint_index("r_ankle_roll")] = -0.2;
  const BaseState base = world.seat_on_ground(Pose{}, q);
  world.reset(base, q, q);
  const DynamicsWorkspace& ws = world.kinematics();
  const BodyState& foot = ws.bodies[static_cast<std::size_t>(s.model.point("r_sole_contact").body)];
  const LinkFrame& frame = s.model.links()[static_cast<std::size_t>(s.model.link_index("r_sole_contact"))];
  double lowest = 1e9;
  for (const double x : {-1.0, 1.0})
    for (const double y : {-1.0, 1.0}) {
      const Eigen::Vector3d corner = foot.origin_m + foot.rotation * (frame.in_body.translation_m +
                                     frame.in_body.rotation * Eigen::Vector3d(x * test::kSoleHalfExtents.x(),
                                                                              y * test::kSoleHalfExtents.y(), 0.0));
      lowest = std::min(lowest, corner.z());
    }
  EXPECT_NEAR(lowest, 0.25 - SimWorld::kSeatDepth_m, 1e-12);
  EXPECT_EQ(right, 0);
  EXPECT_THROW(s.world.seat_on_ground(Pose{}, Eigen::VectorXd::Zero(3)), std::invalid_argument);
}

}  // namespace
}  // namespace safeprio::engine

namespace safeprio::engine {
namespace {

// A world one of whose soles left the ground steps, once reset to the
// seated start, bit for bit as a new world. Bullet's contact solve visits
// the contacts in the order of the dispatcher's manifolds; a lifted sole's
// manifold is released (its bounding box no longer reaches the ground's)
// and a new one is appended when it lands. Standing adds the right sole
// first, so lifting the right one put its manifold after the left one's,
// where a new world has it first: without SimWorld's canonical order (the
// manifolds sorted by their objects' places in the world before every
// solve, docs/ENGINE.md "A canonical contact order") this case fails from
// the first step. Lifting the left sole keeps the order either way.
TEST(FloatingWorld, AWorldWhoseSoleLeftTheGroundStepsAsANewWorldOnceReset) {
  for (const char* lifted : {"l", "r"}) {
    SCOPED_TRACE(lifted);
    test::Standing fresh, used;
    const BaseState seated = used.world.seat_on_ground(Pose{}, used.q0);  // as Standing seats it
    // Hip pitch and knee fold the leg: the sole rises some 10 cm.
    Eigen::VectorXd q = used.q0;
    q[used.model.joint_index(std::string(lifted) + "_hip_pitch")] = 0.8;
    q[used.model.joint_index(std::string(lifted) + "_knee")] = -1.2;
    used.world.reset(seated, q, Eigen::VectorXd::Zero(used.n));
    for (int k = 0; k < 3; ++k) used.world.step(Eigen::VectorXd::Zero(used.n));
    const int foot = lifted[0] == 'l' ? used.left : used.right;
    ASSERT_EQ(used.world.foot_wrench(foot).points, 0);
    ASSERT_GT(used.world.foot_wrench(foot == used.left ? used.right : used.left).points, 0);
    used.world.reset(seated, used.q0, used.q0);
    for (int k = 0; k < 200; ++k) {
      ASSERT_NO_FATAL_FAILURE(fresh.step());
      ASSERT_NO_FATAL_FAILURE(used.step());
      ASSERT_EQ(used.world.q(), fresh.world.q()) << "step " << k;
      ASSERT_EQ(used.world.qd(), fresh.world.qd()) << "step " << k;
      ASSERT_EQ(used.world.base().pose.translation_m, fresh.world.base().pose.translation_m) << "step " << k;
      ASSERT_EQ(used.world.foot_wrench(used.left).normal_N, fresh.world.foot_wrench(fresh.left).normal_N) << k;
      ASSERT_EQ(used.world.foot_wrench(used.right).normal_N, fresh.world.foot_wrench(fresh.right).normal_N) << k;
    }
  }
}

}  // namespace
}  // namespace safeprio::engine
