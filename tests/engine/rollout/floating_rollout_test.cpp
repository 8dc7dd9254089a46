// Rollouts of a standing robot (robot.base.type: floating with contacts):
// the whole-body iCub on both soles, the contact-consistent controller,
// the base state and the feet's wrenches in the recorded series, and a
// robot driven into a fall ending as a violated rollout with a status,
// never a crash or a NaN.
#include "safeprio/engine/rollout/rollout.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "engine/scenario_support.hpp"
#include "engine/standing_scenario.hpp"

namespace safeprio::engine {
namespace {

using testing::start_of;
using testing::standing_text;

TEST(FloatingRollout, StandingRobotReachesKeepsItsFeetAndRecordsTheBase) {
  Eigen::Vector3d hand, com;
  start_of(hand, com);
  EXPECT_NEAR(com.z(), 0.5, 0.15);  // a standing iCub's CoM, above its soles at z = 0
  const Eigen::Vector3d target = hand + Eigen::Vector3d(-0.05, 0.0, 0.05);  // root_link axes: x backward
  const ScenarioModel model(testing::parse_text(standing_text(10, target, com, "2")));
  Rollout rollout(model);
  RolloutOptions options;
  options.record_stride = 10;
  const RolloutResult r = rollout.run_fixed_alpha(Eigen::Vector3d(1.0, 1.0, 0.1), options);
  ASSERT_FALSE(r.diverged) << r.status;
  EXPECT_EQ(r.steps, 2000);
  EXPECT_TRUE(r.feasible());
  EXPECT_TRUE(std::isfinite(r.fitness));
  const TimeSeries& series = r.series;
  const std::size_t last = series.rows() - 1;
  // The base: recorded, seated at the start, still standing at the end.
  const double z0 = series.at(0, series.column("base_z"));
  EXPECT_NEAR(z0, 0.630, 1e-3);  // the soles are 0.630 m below the waist with the legs straight
  EXPECT_NEAR(series.at(last, series.column("base_z")), z0, 0.05);
  const double qw = series.at(last, series.column("base_qw"));
  EXPECT_GT(std::abs(qw), std::cos(0.1));  // tilted by less than 0.2 rad
  for (const char* c : {"base_vx", "base_wz"}) EXPECT_TRUE(std::isfinite(series.at(last, series.column(c))));
  // Both feet carry the robot's weight throughout.
  const double weight = model.robot().total_mass_kg() * 9.81;
  for (std::size_t row = 1; row < series.rows(); ++row) {
    const double fr = series.at(row, series.column("fn_r_sole_contact"));
    const double fl = series.at(row, series.column("fn_l_sole_contact"));
    ASSERT_GT(fr, 0.1 * weight) << "row " << row;
    ASSERT_GT(fl, 0.1 * weight) << "row " << row;
    EXPECT_LT(std::abs(series.at(row, series.column("cop_x_r_sole_contact"))), 0.1);
  }
  // The hand moved toward its target.
  const Eigen::Vector3d end(series.at(last, series.column("pos_r_hand_dh_frame_x")),
                            series.at(last, series.column("pos_r_hand_dh_frame_y")),
                            series.at(last, series.column("pos_r_hand_dh_frame_z")));
  EXPECT_LT((end - target).norm(), 0.6 * (hand - target).norm());
}

// The paper's stiffness on a far target: the first step's whole-body
// acceleration asks a sole to pull on the ground, the robot tips and the
// rollout ends as diverged within 20 ms (every constraint violated), with
// a status that says why (a joint faster than 100 rad/s; a foot that lost
// all its contact points would be named).
TEST(FloatingRollout, AFallingRobotIsAViolatedRolloutNotACrash) {
  Eigen::Vector3d hand, com;
  start_of(hand, com);
  const ScenarioModel model(testing::parse_text(standing_text(70, hand + Eigen::Vector3d(-0.3, 0.0, 0.3), com, "1")));
  Rollout rollout(model);
  const RolloutResult r = rollout.run_fixed_alpha(Eigen::Vector3d(1.0, 0.0, 0.0));
  EXPECT_TRUE(r.diverged);
  EXPECT_LT(r.steps, 20);
  EXPECT_EQ(r.status.rfind("diverged at t = ", 0), 0u) << r.status;
  EXPECT_NE(r.status.find("joint velocity above"), std::string::npos) << r.status;
  EXPECT_FALSE(r.feasible());
  for (double g : r.constraints) EXPECT_EQ(g, kDivergedViolation);
  EXPECT_TRUE(std::isfinite(r.fitness));
  // The same worker runs a standing rollout right after, bitwise as a fresh one.
  const RolloutResult again = rollout.run_fixed_alpha(Eigen::Vector3d(0.0, 1.0, 1.0));
  Rollout fresh(model);
  const RolloutResult first = fresh.run_fixed_alpha(Eigen::Vector3d(0.0, 1.0, 1.0));
  EXPECT_FALSE(again.diverged) << again.status;
  EXPECT_EQ(again.fitness, first.fitness);
  EXPECT_EQ(again.constraints, first.constraints);
}

}  // namespace
}  // namespace safeprio::engine
