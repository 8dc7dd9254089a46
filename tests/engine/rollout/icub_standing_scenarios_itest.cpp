// The paper's E1/E2 done standing (assets/scenarios/icub_e*_standing.yaml):
// the whole-body iCub on a floating base, written in the paper's own frame
// l_sole. Checked against the fixed-base files (whose coordinates are the
// paper's converted by hand into root_link, docs/PAPER.md §6.5) and by the
// start rollout: feasible, standing still, the CoM target the CoM at q0.
#include "safeprio/engine/rollout/rollout.hpp"

#include "engine/scenario_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

namespace safeprio::engine {
namespace {

struct Pair {
  const char* fixed;
  const char* standing;
  int constraints;  // the fixed file's, 2 x 2 x 12 for the legs' position and torque limits, 10 balance
  int parameters;   // the fixed file's and 5 for the CoM task
};
constexpr Pair kPairs[] = {{"icub_e1", "icub_e1_standing", 73 + 48 + 10, 15 + 5},
                           {"icub_e2", "icub_e2_standing", 77 + 48 + 10, 25 + 5}};

const TaskSpec& task(const Scenario& s, const std::string& name) {
  for (const TaskSpec& t : s.tasks)
    if (t.name == name) return t;
  ADD_FAILURE() << "no task " << name;
  return s.tasks.front();
}

// Every target and the wall, taken from the paper's l_sole into root_link
// through the resolved floating base, are the fixed file's hand-converted
// numbers (given to 1e-6 m): the standing robot reaches for the same points
// relative to its waist. Gains, fitness and check points are the fixed file's.
TEST(IcubStandingScenarios, AreTheFixedBaseExperimentsInThePapersSoleFrame) {
  for (const Pair& p : kPairs) {
    SCOPED_TRACE(p.standing);
    const ScenarioModel fixed(load_scenario(testing::scenario_path(p.fixed)));
    const ScenarioModel standing(load_scenario(testing::scenario_path(p.standing)));
    const Scenario& f = fixed.scenario();
    const Scenario& s = standing.scenario();
    EXPECT_EQ(standing.dof(), 29);
    EXPECT_EQ(standing.constraint_count(), p.constraints);
    const std::vector<std::string>& names = standing.constraint_names();
    for (const char* balance : {"cop_x:r_sole_contact", "cop_y:l_sole_contact", "friction:r_sole_contact",
                                "normal_force:l_sole_contact", "com_support", "base_height"})
      EXPECT_NE(std::find(names.begin(), names.end(), balance), names.end()) << balance;
    EXPECT_EQ(s.parameter_count(), p.parameters);
    ASSERT_EQ(s.contacts.feet.size(), 2u);
    const Pose world_to_root = standing.robot().base_pose().inverse();
    for (const TaskSpec& ft : f.tasks) {
      const TaskSpec& st = task(s, ft.name);
      EXPECT_EQ(st.kp, ft.kp) << ft.name;
      EXPECT_EQ(st.kd, ft.kd) << ft.name;
      if (ft.type != TaskType::kCartesianPosition) continue;
      EXPECT_EQ(st.frame, ft.frame);
      EXPECT_LT((world_to_root.apply(st.target) - ft.target).cwiseAbs().maxCoeff(), 1e-6) << ft.name;
    }
    ASSERT_EQ(s.obstacles.size(), 1u);
    EXPECT_LT((world_to_root.apply(s.obstacles[0].pose.translation_m) - f.obstacles[0].pose.translation_m)
                  .cwiseAbs()
                  .maxCoeff(),
              1e-6);
    EXPECT_EQ(s.obstacles[0].half_extents_m, f.obstacles[0].half_extents_m);
    EXPECT_EQ(s.constraints.check_points, f.constraints.check_points);
    EXPECT_EQ(s.constraints.clearance_m, f.constraints.clearance_m);
    EXPECT_EQ(s.fitness.stride, f.fitness.stride);
    ASSERT_EQ(s.fitness.terms.size(), f.fitness.terms.size());
    for (std::size_t j = 0; j < f.fitness.terms.size(); ++j) {
      EXPECT_EQ(s.fitness.terms[j].tasks, f.fitness.terms[j].tasks);
      EXPECT_EQ(s.fitness.terms[j].clip, f.fitness.terms[j].clip);
      EXPECT_EQ(s.fitness.terms[j].scale, f.fitness.terms[j].scale);
    }
    // The upper body starts in the fixed file's pose, the legs straight, and
    // the posture target is the start.
    EXPECT_EQ(s.q0.head(17), f.q0);
    EXPECT_EQ(s.q0.tail(12), Eigen::VectorXd::Zero(12));
    EXPECT_EQ(task(s, "posture").target, s.q0);
    EXPECT_EQ(task(s, "com").type, TaskType::kCenterOfMass);
  }
}

// The start (CoM and posture on) stands still for the 20 s: feasible, the
// seated l_sole at the world's origin (the ground at the soles' lower faces),
// the CoM on its target from the first step, both soles loaded throughout.
TEST(IcubStandingScenarios, StartsAreFeasibleAndStandStill) {
  for (const Pair& p : kPairs) {
    SCOPED_TRACE(p.standing);
    const ScenarioModel model(load_scenario(testing::scenario_path(p.standing)));
    Rollout rollout(model);
    RolloutOptions options;
    options.record_stride = 100;
    const RolloutResult r = rollout.run(model.scenario().optimizer.start, options);
    EXPECT_TRUE(r.status.empty()) << r.status;
    EXPECT_EQ(r.steps, 20000);
    EXPECT_EQ(r.violated_count(), 0);
    EXPECT_GT(r.fitness, -1.0);
    EXPECT_LT(r.fitness, -0.1);
    const TimeSeries& series = r.series;
    const std::size_t last = series.rows() - 1;
    // l_sole is 0.619438 m below the waist with the legs straight (docs/PAPER.md §6.5).
    EXPECT_NEAR(series.at(0, series.column("base_z")), 0.619438, 1e-6);
    EXPECT_NEAR(series.at(last, series.column("base_z")), series.at(0, series.column("base_z")), 1e-4);
    EXPECT_LT(series.at(0, series.column("err_com")), 1e-6);  // the target is given to 1e-6 m
    EXPECT_LT(series.at(last, series.column("err_com")), 1e-4);
    const double weight = model.robot().total_mass_kg() * 9.81;
    // The lighter sole and the worst |sum - m g| over the recorded rows (row 0 is before the first step).
    double lightest = weight, worst_sum = 0.0;
    for (std::size_t row = 1; row < series.rows(); ++row) {
      const Eigen::Vector2d fn(series.at(row, series.column("fn_r_sole_contact")),
                               series.at(row, series.column("fn_l_sole_contact")));
      lightest = std::min(lightest, fn.minCoeff());
      worst_sum = std::max(worst_sum, std::abs(fn.sum() - weight));
    }
    EXPECT_GT(lightest, 0.4 * weight);
    EXPECT_LT(worst_sum, 1e-3 * weight);
    std::printf("%s start: phi = %.6f, normal forces %.2f / %.2f N\n", p.standing, r.fitness,
                series.at(last, series.column("fn_r_sole_contact")), series.at(last, series.column("fn_l_sole_contact")));
  }
}

// A worker whose last rollout tipped the robot runs its next one bit for bit
// as a new worker does: nothing a rollout leaves in its worker (the Bullet
// world's contact cache and solver state, the controller's workspace, the
// recorder) changes the next one. Every task at full weight from t = 0 (a
// hand's stiffness on a 14 cm error) tips E1 standing within milliseconds (a
// joint faster than 100 rad/s at 4 ms); the elbow task alone tips it onto
// the left sole (the right sole's contact lost at 12 ms). Both end before a
// sole is 2.76 mm off the ground, the soles' contact breaking threshold, so
// neither releases a contact manifold: the canonical manifold order that
// makes a released and re-made manifold harmless is checked at the world's
// level, by FloatingWorld.AWorldWhoseSoleLeftTheGroundStepsAsANewWorldOnceReset
// (tests/engine/sim/floating_world_test.cpp).
TEST(IcubStandingScenarios, AWorkerThatTippedTheRobotRunsItsNextRolloutAsANewWorkerDoes) {
  const ScenarioModel model(load_scenario(testing::scenario_path("icub_e1_standing")));
  const int tasks = static_cast<int>(model.scenario().tasks.size());
  ASSERT_EQ(model.scenario().tasks[1].name, "right_elbow");
  Eigen::VectorXd elbow_only = Eigen::VectorXd::Zero(tasks);
  elbow_only[1] = 1.0;
  RolloutOptions recorded;
  recorded.record_stride = 1;
  for (const auto& [alpha, foot] : {std::pair{Eigen::VectorXd(Eigen::VectorXd::Ones(tasks)), "l_sole_contact"},
                                    std::pair{elbow_only, "r_sole_contact"}}) {
    SCOPED_TRACE(foot);
    Rollout worker(model);
    const RolloutResult lifted = worker.run_fixed_alpha(alpha, recorded);
    ASSERT_TRUE(lifted.diverged) << lifted.status;
    const RolloutResult again = worker.run_fixed_alpha(alpha, recorded);
    const RolloutResult fresh = Rollout(model).run_fixed_alpha(alpha, recorded);
    ASSERT_GT(fresh.series.values.size(), 0u);
    EXPECT_EQ(again.status, fresh.status);
    EXPECT_EQ(again.constraints, fresh.constraints);
    EXPECT_EQ(again.series.values, fresh.series.values);
  }
}

}  // namespace
}  // namespace safeprio::engine
