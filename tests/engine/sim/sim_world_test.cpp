// SimWorld: Bullet's motion agrees with the recursive model, state handling,
// energy conservation and robot–obstacle distances.
#include "safeprio/engine/sim/sim_world.hpp"

#include <gtest/gtest.h>

#include <BulletDynamics/Featherstone/btMultiBody.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <limits>

#include "engine/engine_test_support.hpp"

namespace safeprio::engine {
namespace {

// τ = M q̈_d + f must make Bullet produce q̈_d: Bullet's articulated-body
// algorithm and our CRBA/RNEA describe the same machine.
void expect_bullet_follows_inverse_dynamics(const RobotModel& model, std::uint32_t seed) {
  SimWorld world(model);
  auto view = world.make_view();
  std::mt19937 rng(seed);
  const int n = model.dof();
  const double dt = world.options().dt_s;
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = test::random_vector(rng, n, 1.0);
    const Eigen::VectorXd qd = test::random_vector(rng, n, 1.5);
    const Eigen::VectorXd qdd_desired = test::random_vector(rng, n, 4.0);
    world.set_state(q, qd);
    world.update_view(view);
    const Eigen::VectorXd tau = view.mass_matrix * qdd_desired + view.bias;
    world.step(tau);
    const Eigen::VectorXd qdd = (world.qd() - qd) / dt;
    EXPECT_LT((qdd - qdd_desired).cwiseAbs().maxCoeff(), 1e-6) << (qdd - qdd_desired).transpose();
    // Semi-implicit Euler: positions advance with the new velocities.
    EXPECT_LT((world.q() - (q + dt * world.qd())).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(SimWorld, BulletFollowsInverseDynamicsOnABranchyTree) {
  expect_bullet_follows_inverse_dynamics(test::branchy_model(), 1);
}

TEST(SimWorld, BulletFollowsInverseDynamicsOnTheLwr) {
  expect_bullet_follows_inverse_dynamics(load_urdf(test::lwr_urdf()), 2);
}

TEST(SimWorld, BulletFollowsInverseDynamicsOnTheIcubUpperBody) {
  LoadOptions options;
  options.load_collision = false;
  expect_bullet_follows_inverse_dynamics(
      load_urdf(std::string(SAFEPRIO_SOURCE_DIR) + "/assets/robots/icub_upper_body/icub_upper_body.urdf", options), 3);
}

TEST(SimWorld, ViewFramesMatchBulletLinkPositions) {
  const RobotModel model = test::branchy_model();
  SimWorld world(model);
  // Bullet's link frames sit at each body's centre of mass.
  std::vector<int> frames;
  for (int i = 0; i < model.dof(); ++i) frames.push_back(world.request_frame(BodyPoint{i, model.body(i).mass.com_m}));
  auto view = world.make_view();
  std::mt19937 rng(3);
  world.set_state(test::random_vector(rng, model.dof(), 1.0), test::random_vector(rng, model.dof(), 1.0));
  world.update_view(view);
  btMultiBody& body = world.bullet_body();
  for (int i = 0; i < model.dof(); ++i) {
    const btVector3 com = body.localPosToWorld(i, btVector3(0, 0, 0));
    const Eigen::Vector3d expected(com.x(), com.y(), com.z());
    EXPECT_LT((view.frames[static_cast<std::size_t>(frames[static_cast<std::size_t>(i)])].position_m - expected).norm(),
              1e-12)
        << "body " << i;
  }
}

// A frame whose ViewRequest bit is clear gets the position and velocity of a
// full fill, bit for bit, and keeps its earlier Jacobian and J̇ q̇ (here NaN,
// so a fill would show); the other frames are filled in full.
TEST(SimWorld, AFrameWithoutItsJacobianBitGetsPositionAndVelocityOnly) {
  const RobotModel model = load_urdf(test::lwr_urdf());
  SimWorld world(model);
  const int ee = world.request_frame("ee"), elbow = world.request_frame("dh_frame_4");
  auto full = world.make_view(), lean = world.make_view();
  std::mt19937 rng(5);
  world.set_state(test::random_vector(rng, model.dof(), 1.0), test::random_vector(rng, model.dof(), 1.5));
  world.update_view(full);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (auto& f : lean.frames) {
    f.jacobian.setConstant(nan);
    f.jdot_qdot_mps2.setConstant(nan);
  }
  control::ViewRequest request;
  request.frame_jacobians = ~(std::uint64_t{1} << ee);
  world.update_view(lean, request);
  for (const int k : {ee, elbow}) {
    const auto& a = full.frames[static_cast<std::size_t>(k)];
    const auto& b = lean.frames[static_cast<std::size_t>(k)];
    EXPECT_EQ(a.position_m, b.position_m) << k;
    EXPECT_EQ(a.velocity_mps, b.velocity_mps) << k;
    EXPECT_TRUE(a.jacobian.allFinite());
  }
  const auto& skipped = lean.frames[static_cast<std::size_t>(ee)];
  EXPECT_TRUE(skipped.jacobian.array().isNaN().all());
  EXPECT_TRUE(skipped.jdot_qdot_mps2.array().isNaN().all());
  const auto& filled = lean.frames[static_cast<std::size_t>(elbow)];
  EXPECT_EQ(filled.jacobian, full.frames[static_cast<std::size_t>(elbow)].jacobian);
  EXPECT_EQ(filled.jdot_qdot_mps2, full.frames[static_cast<std::size_t>(elbow)].jdot_qdot_mps2);
  // The elbow's velocity is its Jacobian times q̇ (an independent check of the fill).
  EXPECT_LT((filled.jacobian * world.qd() - filled.velocity_mps).norm(), 1e-12);
}

TEST(SimWorld, ResetRestoresTheStateAndReplaysBitwise) {
  const RobotModel model = load_urdf(test::lwr_urdf());
  SimWorld world(model);
  const int n = model.dof();
  const Eigen::VectorXd q0 = Eigen::VectorXd::LinSpaced(n, -0.5, 0.7);
  const Eigen::VectorXd tau = Eigen::VectorXd::LinSpaced(n, 3.0, -2.0);
  auto run = [&] {
    world.reset(q0, Eigen::VectorXd::Zero(n));
    for (int k = 0; k < 300; ++k) world.step(tau);
    return std::make_pair(Eigen::VectorXd(world.q()), world.time_s());
  };
  const auto first = run();
  const auto second = run();
  EXPECT_TRUE(first.first == second.first);  // bitwise
  EXPECT_EQ(first.second, second.second);
  EXPECT_NEAR(first.second, 0.3, 1e-12);
  world.reset(q0, Eigen::VectorXd::Zero(n));
  EXPECT_EQ(world.time_s(), 0.0);
  EXPECT_TRUE(world.q() == q0);
}

TEST(SimWorld, DivergenceIsReportedNotHidden) {
  const RobotModel model = load_urdf(test::lwr_urdf());
  SimWorld world(model);
  EXPECT_TRUE(world.state_finite());
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(model.dof());
  tau[0] = std::numeric_limits<double>::quiet_NaN();
  world.step(tau);
  EXPECT_FALSE(world.state_finite());
}

// Largest |E(t) − E(0)| over 10 s of free motion (τ = 0, no damping).
double max_energy_error(const RobotModel& model, const Eigen::VectorXd& q0, double dt_s) {
  WorldOptions options;
  options.dt_s = dt_s;
  SimWorld world(model, options);
  const int n = model.dof();
  world.reset(q0, Eigen::VectorXd::Zero(n));
  const Eigen::Vector3d g = options.gravity_mps2;
  const double e0 = total_energy(model, world.kinematics(), g);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  double max_error = 0.0;
  const int steps = static_cast<int>(std::lround(10.0 / dt_s));
  for (int k = 0; k < steps; ++k) {
    world.step(zero);
    max_error = std::max(max_error, std::abs(total_energy(model, world.kinematics(), g) - e0));
  }
  return max_error;
}

// The double pendulum released horizontally swings through its full range
// (|q̇| up to ~35 rad/s, E0 = 19.6 J above the pivot height). Bullet's
// semi-implicit Euler does not drift secularly; its energy error is
// first-order in dt. Measured: max |ΔE| = 0.318 J at 1 ms, 0.163 J at 0.5 ms,
// 0.088 J at 0.25 ms. Asserted: ≤ 0.45 J at 1 ms (the motion is chaotic, so
// the peak error varies with round-off across compilers; 40 % margin) and a
// halving when dt halves (ratio 0.35–0.65), the signature of integrator error
// rather than a model mismatch (which would not vanish with dt).
TEST(SimWorld, EnergyErrorInFreeMotionIsBoundedAndFirstOrderInDt) {
  const RobotModel model = test::double_pendulum();
  const Eigen::VectorXd q0 = Eigen::VectorXd::Zero(2);
  const double at_1ms = max_energy_error(model, q0, 1e-3);
  const double at_half_ms = max_energy_error(model, q0, 5e-4);
  std::printf("double pendulum, 10 s free motion: max |E - E0| = %.4f J (1 ms), %.4f J (0.5 ms)\n", at_1ms,
              at_half_ms);
  EXPECT_LT(at_1ms, 0.45);
  EXPECT_GT(at_1ms, 1e-3);  // a real swing, not a resting pendulum
  EXPECT_GT(at_half_ms / at_1ms, 0.35);
  EXPECT_LT(at_half_ms / at_1ms, 0.65);
}

TEST(SimWorld, GravityCompensationHoldsABranchyTreeStill) {
  const RobotModel model = test::branchy_model();
  SimWorld world(model);
  auto view = world.make_view();
  std::mt19937 rng(5);
  const Eigen::VectorXd q0 = test::random_vector(rng, model.dof(), 1.0);
  world.reset(q0, Eigen::VectorXd::Zero(model.dof()));
  for (int k = 0; k < 1000; ++k) {
    world.update_view(view);
    world.step(view.bias);
  }
  EXPECT_LT((world.q() - q0).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(SimWorld, CheckPointDistancesFollowTheRobot) {
  const RobotModel model = load_urdf(test::lwr_urdf());
  SimWorld world(model);
  Pose wall;
  wall.translation_m = {0.125, -0.5, 0.725};
  const int box = world.add_box("wall", wall, {0.175, 0.005, 0.275});
  const int floor = world.add_plane("floor", {0, 0, 2}, 0.0);
  const int ball = world.add_sphere("ball", {0.5518, 0.0, 1.0}, 0.1);
  const int ee = world.add_check_point("ee", 0.02);
  const int elbow = world.add_check_point("dh_frame_4");
  const double deg = M_PI / 180.0;
  Eigen::VectorXd q0(7);
  q0 << 0, 90 * deg, 0, -90 * deg, 0, 90 * deg, 0;
  world.reset(q0, Eigen::VectorXd::Zero(7));
  Eigen::MatrixXd d(2, 3);
  world.check_point_distances(d);
  // ee at (0.5518, 0, 0.70), elbow at (0.4, 0, 0.31).
  EXPECT_NEAR(d(ee, floor), 0.70 - 0.02, 1e-12);
  EXPECT_NEAR(d(elbow, floor), 0.31, 1e-12);
  EXPECT_NEAR(d(ee, ball), 0.30 - 0.1 - 0.02, 1e-12);
  const double dx = 0.5518 - 0.30, dy = 0.5 - 0.005;
  EXPECT_NEAR(d(ee, box), std::hypot(dx, dy) - 0.02, 1e-12);
  const DistanceResult witness = world.check_point_distance(ee, box);
  EXPECT_NEAR(witness.on_obstacle_m.x(), 0.30, 1e-12);
  EXPECT_NEAR(witness.on_obstacle_m.y(), -0.495, 1e-12);
  EXPECT_NEAR((witness.on_robot_m - witness.on_obstacle_m).norm(), witness.distance_m, 1e-12);
}

TEST(SimWorld, LinkShapeDistanceUsesTheHulls) {
  const RobotModel model = load_urdf(test::lwr_urdf());
  SimWorld world(model);
  const int floor = world.add_plane("table", {0, 0, 1}, -0.2);
  Pose pose;
  pose.translation_m = {0.0, 0.0, 0.21};
  pose.rotation = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const int box = world.add_box("block", pose, {0.02, 0.02, 0.02});
  world.reset();
  // Link 1 is a 24-sided prism of radius 0.065 from z = 0.11 to 0.31 about the z axis.
  const DistanceResult to_floor = world.body_distance(0, floor);
  EXPECT_NEAR(to_floor.distance_m, 0.11 + 0.2, 1e-9);
  // The block sits inside link 1's prism: penetration. Its deepest escape is
  // sideways: prism apothem 0.065 cos(π/24) plus the block's half extent
  // along that face normal.
  const DistanceResult inside = world.body_distance(0, box);
  EXPECT_LT(inside.distance_m, -0.05);
  EXPECT_EQ(world.body_distance(0, box).distance_m, inside.distance_m);
}

}  // namespace
}  // namespace safeprio::engine

namespace safeprio::engine {
namespace {

TEST(SimWorld, MissizedOutputsAreRejected) {
  const RobotModel model = load_urdf(test::lwr_urdf());
  SimWorld world(model);
  auto view = world.make_view();
  world.request_frame("ee");  // the view predates this request
  EXPECT_THROW(world.update_view(view), std::invalid_argument);
  world.add_sphere("ball", {1, 0, 0}, 0.1);
  world.add_check_point("ee");
  Eigen::MatrixXd wrong(2, 1);
  EXPECT_THROW(world.check_point_distances(wrong), std::invalid_argument);
  EXPECT_THROW(world.request_frame("no_such_link"), std::invalid_argument);
}

}  // namespace
}  // namespace safeprio::engine
