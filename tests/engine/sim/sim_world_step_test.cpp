// SimWorld's direct multibody step (the default) against Bullet's own world
// pipeline, btMultiBodyDynamicsWorld::stepSimulation(dt, 0, dt): from random
// states under random torques both must produce the same q and q̇ to the
// last bit, on a serial 7-DOF arm, a planar pendulum and a branchy tree with
// a prismatic joint, with obstacles in the world, a tilted gravity and an
// active velocity clamp. And step_bare, the step without the feet's contact
// wrenches, against step on the standing iCub.
#include "safeprio/engine/sim/sim_world.hpp"
#include "safeprio/engine/model/urdf_loader.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "engine/engine_test_support.hpp"
#include "engine/standing_support.hpp"

namespace safeprio::engine {
namespace {

// Bitwise, so −0 ≠ +0 and NaN payloads count: stricter than operator==.
bool same_bits(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), static_cast<std::size_t>(a.size()) * sizeof(double)) == 0;
}

struct RunSpec {
  double q_scale_rad = 1.5;
  double qd_scale = 2.0;
  double tau_scale = 10.0;  // N m (N for prismatic joints)
  int steps = 3000;
  int steps_per_state = 500;  // a fresh random state this often
};

struct RunStats {
  double max_abs_qd = 0.0;
  double min_travel = std::numeric_limits<double>::infinity();  // smallest |Δq| over one segment
};

// Steps a direct world and a world-pipeline world side by side and asserts
// identical bits after every step.
RunStats expect_direct_step_equals_world_pipeline(const RobotModel& model, WorldOptions options, const RunSpec& spec,
                                                  std::uint32_t seed) {
  options.use_world_pipeline = false;
  SimWorld direct(model, options);
  options.use_world_pipeline = true;
  SimWorld pipeline(model, options);
  // The pipeline's world holds the obstacles as static collision objects;
  // the broadphase and narrowphase run over them every step.
  for (SimWorld* world : {&direct, &pipeline}) {
    Pose wall;
    wall.translation_m = {0.3, -0.2, 0.5};
    world->add_box("wall", wall, {0.2, 0.01, 0.3});
    world->add_plane("floor", {0, 0, 1}, -0.2);
    world->add_sphere("ball", {0.1, 0.4, 0.6}, 0.1);
  }
  const int n = model.dof();
  std::mt19937 rng(seed);
  RunStats stats;
  Eigen::VectorXd segment_start;
  for (int k = 0; k < spec.steps; ++k) {
    if (k % spec.steps_per_state == 0) {
      if (k > 0) stats.min_travel = std::min(stats.min_travel, (direct.q() - segment_start).norm());
      const Eigen::VectorXd q = test::random_vector(rng, n, spec.q_scale_rad);
      const Eigen::VectorXd qd = test::random_vector(rng, n, spec.qd_scale);
      direct.set_state(q, qd);
      pipeline.set_state(q, qd);
      segment_start = q;
    }
    const Eigen::VectorXd tau = test::random_vector(rng, n, spec.tau_scale);
    direct.step(tau);
    pipeline.step(tau);
    if (!same_bits(direct.q(), pipeline.q()) || !same_bits(direct.qd(), pipeline.qd())) {
      ADD_FAILURE() << "step " << k << ": direct and world-pipeline states differ\n q   " << direct.q().transpose()
                    << "\n vs  " << pipeline.q().transpose() << "\n qd  " << direct.qd().transpose() << "\n vs  "
                    << pipeline.qd().transpose();
      return stats;
    }
    EXPECT_TRUE(direct.state_finite());
    stats.max_abs_qd = std::max(stats.max_abs_qd, direct.qd().cwiseAbs().maxCoeff());
  }
  stats.min_travel = std::min(stats.min_travel, (direct.q() - segment_start).norm());
  EXPECT_EQ(direct.time_s(), pipeline.time_s());
  return stats;
}

TEST(SimWorldStep, DirectStepEqualsWorldPipelineBitwiseOnTheLwr) {
  RunSpec spec;
  spec.tau_scale = 30.0;
  const RunStats stats = expect_direct_step_equals_world_pipeline(load_urdf(test::lwr_urdf()), {}, spec, 11);
  EXPECT_GT(stats.min_travel, 0.05);  // every segment really moved
}

TEST(SimWorldStep, DirectStepEqualsWorldPipelineBitwiseOnADoublePendulum) {
  RunSpec spec;
  spec.q_scale_rad = 3.0;
  spec.qd_scale = 5.0;
  spec.tau_scale = 5.0;
  const RunStats stats = expect_direct_step_equals_world_pipeline(test::double_pendulum(), {}, spec, 12);
  EXPECT_GT(stats.min_travel, 0.05);
}

TEST(SimWorldStep, DirectStepEqualsWorldPipelineBitwiseOnABranchyTreeWithAPrismaticJoint) {
  RunSpec spec;
  spec.q_scale_rad = 0.5;  // the prismatic joint's offset, m, stays moderate
  spec.tau_scale = 3.0;
  const RunStats stats = expect_direct_step_equals_world_pipeline(test::branchy_model(), {}, spec, 13);
  EXPECT_GT(stats.min_travel, 0.05);
}

// The direct step applies the world's gravity itself; a tilted vector and a
// different dt must still match the pipeline.
TEST(SimWorldStep, DirectStepEqualsWorldPipelineWithTiltedGravityAndAnotherDt) {
  WorldOptions options;
  options.gravity_mps2 = Eigen::Vector3d(1.5, -2.0, -9.0);
  options.dt_s = 2.5e-4;
  RunSpec spec;
  spec.tau_scale = 20.0;
  spec.steps = 2000;
  expect_direct_step_equals_world_pipeline(load_urdf(test::lwr_urdf()), options, spec, 14);
}

// With the clamp set below the motion's speeds, Bullet caps q̇ at exactly the
// limit; the direct step must clamp in the same place.
TEST(SimWorldStep, DirectStepClampsVelocitiesLikeTheWorldPipeline) {
  WorldOptions options;
  options.max_coordinate_velocity = 1.0;
  RunSpec spec;
  spec.qd_scale = 0.9;
  spec.tau_scale = 60.0;
  spec.steps = 2000;
  const RunStats stats = expect_direct_step_equals_world_pipeline(load_urdf(test::lwr_urdf()), options, spec, 15);
  EXPECT_EQ(stats.max_abs_qd, 1.0);  // the clamp was hit, and holds exactly
}

TEST(SimWorldStep, DirectStepPropagatesNonFiniteTorques) {
  const RobotModel model = load_urdf(test::lwr_urdf());
  SimWorld world(model);
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(model.dof());
  tau[2] = std::numeric_limits<double>::infinity();
  world.step(tau);
  EXPECT_FALSE(world.state_finite());
}

// step_bare is step without measuring the contact wrenches: on the standing
// iCub under the same torques, two worlds, one stepped by each, keep the same
// q, q̇ and base to the last bit (the measurement does not touch Bullet),
// and step_bare leaves foot_wrench as it was (the reset's: no points).
TEST(SimWorldStep, StepBareIsTheStepWithoutTheContactWrenches) {
  test::Standing s;
  test::Standing bare;
  for (int k = 0; k < 300; ++k) {
    ASSERT_NO_FATAL_FAILURE(s.step());  // step(τ) with the controller's τ
    bare.world.step_bare(s.tau);
    ASSERT_TRUE(same_bits(s.world.q(), bare.world.q())) << "step " << k;
    ASSERT_TRUE(same_bits(s.world.qd(), bare.world.qd())) << "step " << k;
    ASSERT_EQ(s.world.base().pose.translation_m, bare.world.base().pose.translation_m) << "step " << k;
    ASSERT_EQ(s.world.base().pose.rotation, bare.world.base().pose.rotation) << "step " << k;
    ASSERT_EQ(s.world.base().velocity_mps, bare.world.base().velocity_mps) << "step " << k;
    ASSERT_EQ(s.world.base().omega_radps, bare.world.base().omega_radps) << "step " << k;
    EXPECT_GT(s.world.foot_wrench(s.right).points, 0);
    EXPECT_EQ(bare.world.foot_wrench(bare.right).points, 0);
    EXPECT_EQ(bare.world.foot_wrench(bare.left).normal_N, 0.0);
  }
  EXPECT_EQ(bare.world.time_s(), s.world.time_s());
}

}  // namespace
}  // namespace safeprio::engine
