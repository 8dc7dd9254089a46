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

namespace safeprio::engine {
namespace {

std::string list(const Eigen::VectorXd& x) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < x.size(); ++i) s += (i ? ", " : "") + std::to_string(x[i]);
  return s + "]";
}

// Legs and torso straight, the arms a little out (shoulder roll 0.3 rad)
// and bent (elbows 0.5 rad; their lower limit is 0.26), a right-hand task,
// a CoM task and the posture at q0, gains kp (s⁻²) with kd = 2 √kp.
std::string standing_text(double hand_kp, const Eigen::Vector3d& hand_target, const Eigen::Vector3d& com_target,
                          const std::string& duration_s) {
  Eigen::VectorXd q0 = Eigen::VectorXd::Zero(29);
  q0[16] = q0[23] = 0.3;  // l_, r_shoulder_roll
  q0[18] = q0[25] = 0.5;  // l_, r_elbow
  const std::string zeros = list(q0);
  auto gains = [](double kp) { return "kp: " + std::to_string(kp) + ", kd: " + std::to_string(2.0 * std::sqrt(kp)); };
  return "name: standing\n"
         "robot:\n  urdf: " SAFEPRIO_SOURCE_DIR "/assets/robots/icub/icub.urdf\n  base: floating\n"
         "contacts:\n  friction: 1.0\n  ground_height: 0.0\n  feet:\n"
         "    - {frame: r_sole_contact, size: [0.1989, 0.098, 0.0105]}\n"
         "    - {frame: l_sole_contact, size: [0.1989, 0.098, 0.0105]}\n"
         "initial_state:\n  q: " + zeros + "\n"
         "tasks:\n"
         "  - {name: right_hand, type: cartesian_position, frame: r_hand_dh_frame, target: " + list(hand_target) + ", " +
         gains(hand_kp) + "}\n"
         "  - {name: com, type: center_of_mass, target: " + list(com_target) + ", " + gains(10) + "}\n"
         "  - {name: posture, type: posture, target: " + zeros + ", " + gains(10) + "}\n"
         "priorities: {rbf_per_task: 2}\n"
         "constraints: {joint_position: true, torque: false}\n"
         "fitness:\n  terms:\n    - {type: tracking, task: right_hand, norm: l2}\n"
         "episode: {duration: " + duration_s + ", dt: 0.001}\n";
}

// The right hand and the CoM at the seated start (one gravity-compensated step).
void start_of(Eigen::Vector3d& hand, Eigen::Vector3d& com) {
  const ScenarioModel model(
      testing::parse_text(standing_text(10, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), "0.001")));
  Rollout rollout(model);
  rollout.run_fixed_alpha(Eigen::Vector3d::Zero());
  DynamicsWorkspace ws = rollout.world().kinematics();
  hand = point_position(ws, model.robot().point("r_hand_dh_frame"));
  Eigen::Vector3d v, a;
  Eigen::Matrix<double, 3, Eigen::Dynamic> jacobian(3, 6 + model.dof());
  center_of_mass_kinematics_floating(model.robot(), ws, com, v, jacobian, a);
}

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
// acceleration asks a sole to pull on the ground, it lifts, and the rollout
// ends as diverged (every constraint violated) with a status naming the foot.
TEST(FloatingRollout, AFallingRobotIsAViolatedRolloutNotACrash) {
  Eigen::Vector3d hand, com;
  start_of(hand, com);
  const ScenarioModel model(testing::parse_text(standing_text(70, hand + Eigen::Vector3d(-0.3, 0.0, 0.3), com, "1")));
  Rollout rollout(model);
  const RolloutResult r = rollout.run_fixed_alpha(Eigen::Vector3d(1.0, 0.0, 0.0));
  EXPECT_TRUE(r.diverged);
  EXPECT_LT(r.steps, 1000);
  EXPECT_NE(r.status.find("lost contact"), std::string::npos) << r.status;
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
