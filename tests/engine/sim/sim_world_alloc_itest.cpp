// The per-step path (step, update_view, check-point distances, a GJK body
// distance, a whole rollout) performs no heap allocation; every malloc of the
// measured code is counted (common/malloc_counter.hpp).
#include "safeprio/control/multi_task_controller.hpp"
#include "safeprio/engine/rollout/rollout.hpp"
#include "safeprio/engine/scenario/scenario_model.hpp"
#include "safeprio/engine/sim/sim_world.hpp"
#include "safeprio/engine/model/urdf_loader.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <memory>
#include <vector>
#include <string>

#include "common/malloc_counter.hpp"
#include "engine/engine_test_support.hpp"
#include "engine/scenario_support.hpp"
#include "engine/standing_scenario.hpp"
#include "engine/standing_support.hpp"

namespace safeprio::engine {
namespace {

using safeprio::test::g_allocations;
using safeprio::test::g_counting;

struct CountedRun {
  RolloutResult warm;  // the first run
  long allocations;    // of the second
};

/// Runs alpha once (the caches warm up), then counts the allocations of the
/// same run again, which must take as many steps.
CountedRun count_second_run(Rollout& rollout, const Eigen::VectorXd& alpha, const RolloutOptions& options = {}) {
  CountedRun c{rollout.run_fixed_alpha(alpha, options), 0};
  g_allocations = 0;
  g_counting = true;
  const RolloutResult r = rollout.run_fixed_alpha(alpha, options);
  g_counting = false;
  EXPECT_EQ(r.steps, c.warm.steps);
  c.allocations = g_allocations.load();
  return c;
}

/// A 3 s episode allocates as often as a 1 s one (2000 steps more), and the
/// 1 s one fewer than 20 times.
void expect_no_allocation_per_step(const std::function<long(const std::string& duration_s)>& allocations_of,
                                   const std::string& what) {
  const long short_run = allocations_of("1");
  const long long_run = allocations_of("3");
  EXPECT_EQ(long_run, short_run) << what << "2000 more steps allocated " << long_run - short_run << " more times";
  EXPECT_LT(short_run, 20) << what;
}

TEST(SimWorldAllocations, StepViewAndDistancesDoNotAllocate) {
  if (!SAFEPRIO_COUNT_ALLOCATIONS) GTEST_SKIP() << "sanitizer build: malloc is the sanitizer's";
  const RobotModel model = load_urdf(test::lwr_urdf());
  SimWorld world(model);
  Pose wall;
  wall.translation_m = {0.125, -0.5, 0.725};
  const int box = world.add_box("wall", wall, {0.175, 0.005, 0.275});
  world.add_plane("floor", {0, 0, 1}, 0.0);
  for (const char* frame : {"ee", "dh_frame_4", "dh_frame_6"}) world.request_frame(frame);
  world.request_orientation("ee");
  world.request_center_of_mass();
  for (const char* point : {"ee", "dh_frame_6", "dh_frame_5", "dh_frame_4"}) world.add_check_point(point, 0.01);
  auto view = world.make_view();
  Eigen::MatrixXd distances(4, 2);
  const Eigen::VectorXd q0 = Eigen::VectorXd::Constant(7, 0.2), zero = Eigen::VectorXd::Zero(7);
  world.reset(q0, zero);
  world.update_view(view);
  world.step(view.bias);  // Bullet sizes its scratch arrays on the first step
  double sink = 0.0;
  g_allocations = 0;
  g_counting = true;
  for (int k = 0; k < 500; ++k) {
    world.update_view(view);
    world.check_point_distances(distances);
    sink += world.body_distance(6, box).distance_m;
    world.step(view.bias);
  }
  world.reset(q0, zero);
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_TRUE(std::isfinite(sink));
}

// A floating base: the view (M, h, J_c, full-width Jacobians), the
// contact-consistent controller with a hand, the posture and the CoM on,
// and Bullet's step with both soles in contact (collision detection, the
// contact solver, the measured wrenches).
TEST(SimWorldAllocations, AFloatingStepWithItsControllerDoesNotAllocate) {
  if (!SAFEPRIO_COUNT_ALLOCATIONS) GTEST_SKIP() << "sanitizer build: malloc is the sanitizer's";
  test::Standing s;
  std::vector<std::unique_ptr<control::Task>> tasks;
  const int hand = s.world.request_frame("r_hand_dh_frame");
  s.world.request_center_of_mass();
  const Eigen::Vector3d gain = Eigen::Vector3d::Constant(10.0);
  tasks.push_back(std::make_unique<control::CartesianPositionTask>("hand", hand, Eigen::Vector3d(-0.2, 0.1, 0.1), gain,
                                                                   gain));
  tasks.push_back(std::make_unique<control::PostureTask>("posture", s.q0, Eigen::VectorXd::Constant(s.n, 10.0),
                                                         Eigen::VectorXd::Constant(s.n, 6.0)));
  tasks.push_back(std::make_unique<control::CenterOfMassTask>("com", Eigen::Vector3d(0, 0, 0.5), gain, gain));
  control::MultiTaskController controller(s.n, std::move(tasks), std::vector<control::TaskTorqueSettings>(3), 12);
  auto view = s.world.make_view();
  const Eigen::VectorXd alpha = Eigen::Vector3d(0.5, 0.2, 0.5);
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(s.n);
  for (int k = 0; k < 5; ++k) {  // Bullet sizes its pools on the first steps
    s.world.update_view(view);
    ASSERT_TRUE(controller.compute(view, alpha, tau));
    s.world.step(tau);
  }
  g_allocations = 0;
  g_counting = true;
  for (int k = 0; k < 500; ++k) {
    s.world.update_view(view);
    controller.compute(view, alpha, tau);
    s.world.step(tau);
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_GT(s.world.foot_wrench(0).normal_N, 0.0);
  EXPECT_TRUE(s.world.state_finite());
}

// A whole episode (priorities, controller with every task on, constraint and
// fitness samples, Bullet) allocates the same for 1 s as for 3 s: only the
// per-rollout result, never per step.
TEST(RolloutAllocations, CountDoesNotGrowWithTheEpisodeLength) {
  if (!SAFEPRIO_COUNT_ALLOCATIONS) GTEST_SKIP() << "sanitizer build: malloc is the sanitizer's";
  // rb1_orientation: also the orientation task's view filling and error;
  // rb1_geometry: the link-geometry distances (GJK, culling, penetration).
  for (const char* name : {"rb2", "rb1_orientation", "rb1_geometry"}) {
    auto allocations_of = [name](const std::string& duration_s) {
      const ScenarioModel model(testing::parse_text(testing::short_rb(name, duration_s)));
      Rollout rollout(model);
      const Eigen::VectorXd alpha = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(model.scenario().tasks.size()), 0.5);
      const CountedRun c = count_second_run(rollout, alpha);
      EXPECT_FALSE(c.warm.diverged) << c.warm.status;
      return c.allocations;
    };
    expect_no_allocation_per_step(allocations_of, std::string(name) + ": ");
  }
}

// A standing rollout with every balance constraint (the feet's wrenches, the
// support polygon, the CoM and the soles' poses) allocates nothing per step.
TEST(RolloutAllocations, AStandingRolloutWithBalanceConstraintsDoesNotAllocatePerStep) {
  if (!SAFEPRIO_COUNT_ALLOCATIONS) GTEST_SKIP() << "sanitizer build: malloc is the sanitizer's";
  Eigen::Vector3d hand, com;
  testing::start_of(hand, com);
  auto allocations_of = [&](const std::string& duration_s) {
    const ScenarioModel model(testing::parse_text(testing::standing_text(
        10, hand, com, duration_s, ", sample_stride: 1, balance: {cop_margin: 0.01, min_base_height: 0.45}")));
    EXPECT_EQ(model.constraints().balance_count(), 10);
    Rollout rollout(model);
    const CountedRun c = count_second_run(rollout, Eigen::Vector3d(0.0, 1.0, 1.0));
    EXPECT_FALSE(c.warm.diverged) << c.warm.status;
    EXPECT_TRUE(c.warm.feasible());
    return c.allocations;
  };
  expect_no_allocation_per_step(allocations_of, "standing: ");
}

// A perturbed worker (plant masses, friction, torque noise, delay, offsets)
// allocates nothing per step either.
TEST(RolloutAllocations, APerturbedRolloutDoesNotAllocatePerStep) {
  if (!SAFEPRIO_COUNT_ALLOCATIONS) GTEST_SKIP() << "sanitizer build: malloc is the sanitizer's";
  auto allocations_of = [](const std::string& duration_s) {
    std::string text = testing::short_rb("rb1", duration_s);
    text += "robustness: {rollouts: 2, mass: 0.1, com: 0.01, damping: [0, 0.2], friction: [0, 0.1], q0: 0.03, "
            "target: 0.01, torque_noise: 0.5, delay: 1, obstacles: 0.01}\n";
    const ScenarioModel model(testing::parse_text(text));
    const Perturbation p = sample_perturbation(model.scenario(), model.dof(), 99);
    EXPECT_TRUE(p.delay && p.changes_plant());
    Rollout rollout(model, p);
    return count_second_run(rollout, Eigen::VectorXd::Constant(3, 0.5)).allocations;
  };
  expect_no_allocation_per_step(allocations_of, "");
}

// A recorded rollout (every step a row: the state, torques, priorities,
// task errors, every check-point, link and self distance, the Cartesian
// positions; standing: the base, the feet's wrenches, the CoM, the soles and
// the balance values) allocates nothing per row either: the series is
// reserved once for every row, and the row's scratch is the worker's.
// Per rollout, the series' column names allocate (at most one string each,
// beyond the short-string buffer): they are not counted against the 20.
TEST(RolloutAllocations, ARecordedRolloutAllocatesNothingPerRow) {
  if (!SAFEPRIO_COUNT_ALLOCATIONS) GTEST_SKIP() << "sanitizer build: malloc is the sanitizer's";
  RolloutOptions every_step;
  every_step.record_stride = 1;
  for (const char* name : {"rb2", "rb1_geometry"}) {
    auto allocations_of = [&](const std::string& duration_s) {
      const ScenarioModel model(testing::parse_text(testing::short_rb(name, duration_s)));
      Rollout rollout(model);
      const Eigen::VectorXd alpha = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(model.scenario().tasks.size()), 0.5);
      const CountedRun c = count_second_run(rollout, alpha, every_step);
      EXPECT_FALSE(c.warm.diverged) << c.warm.status;
      EXPECT_EQ(c.warm.series.rows(), static_cast<std::size_t>(c.warm.steps));
      return c.allocations - static_cast<long>(c.warm.series.columns.size());
    };
    expect_no_allocation_per_step(allocations_of, std::string(name) + " recorded: ");
  }
  Eigen::Vector3d hand, com;
  testing::start_of(hand, com);
  auto standing_allocations_of = [&](const std::string& duration_s) {
    const ScenarioModel model(testing::parse_text(testing::standing_text(
        10, hand, com, duration_s, ", balance: {cop_margin: 0.01, min_base_height: 0.45}")));
    Rollout rollout(model);
    const CountedRun c = count_second_run(rollout, Eigen::Vector3d(0.0, 1.0, 1.0), every_step);
    EXPECT_FALSE(c.warm.diverged) << c.warm.status;
    EXPECT_EQ(c.warm.series.rows(), static_cast<std::size_t>(c.warm.steps));
    return c.allocations - static_cast<long>(c.warm.series.columns.size());
  };
  expect_no_allocation_per_step(standing_allocations_of, "standing recorded: ");
}

}  // namespace
}  // namespace safeprio::engine
