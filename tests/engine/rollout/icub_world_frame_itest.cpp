// The paper's iCub experiment E1 (docs/PAPER.md §6) on the real iCub
// description (../shared/real-models/icub; skipped when absent), written
// twice: once with robot.world_frame: l_sole and the paper's coordinates as
// printed, once with every coordinate converted by hand into the root frame
// by the rule of docs/PAPER.md §6.5, p_root = (0.007282 − x, −0.070175 − y,
// z − 0.619438). Both must give the same rollout, up to the rounding of the
// six-decimal offsets of that rule.
#include "safeprio/engine/rollout/rollout.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <filesystem>
#include <numbers>
#include <sstream>

#include "engine/engine_test_support.hpp"

namespace safeprio::engine {
namespace {

std::string vec(const Eigen::Vector3d& v) {
  std::ostringstream out;
  out.precision(17);
  out << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return out.str();
}

// E1 with the world either the left sole (paper coordinates) or the root.
std::string e1_text(bool world_is_sole) {
  auto at = [&](double x, double y, double z) {
    return vec(world_is_sole ? Eigen::Vector3d(x, y, z) : Eigen::Vector3d(0.007282 - x, -0.070175 - y, z - 0.619438));
  };
  const std::string dir = test::icub_dir();
  // The wall of docs/PAPER.md §6.2: x = 0.25 ± 0.005, y in [-0.178, 0.042], z in [0.45, 1.0].
  return "name: icub_e1\n"
         "robot:\n"
         "  urdf: " + dir + "/model.urdf\n"
         "  packages: {iCub: " + dir + "}\n"
         "  actuated_joints: [torso_pitch, torso_roll, torso_yaw, r_shoulder_pitch, r_shoulder_roll, r_shoulder_yaw,\n"
         "                    r_elbow, r_wrist_prosup, r_wrist_pitch, r_wrist_yaw, l_shoulder_pitch, l_shoulder_roll,\n"
         "                    l_shoulder_yaw, l_elbow, l_wrist_prosup, l_wrist_pitch, l_wrist_yaw]\n" +
         (world_is_sole ? "  world_frame: l_sole\n" : "") +
         "initial_state:\n"
         "  q_deg: [0, 0, 0, 0, 30, 0, 45, 0, 0, 0, -20, 30, 0, 45, 0, 0, 0]\n"
         "tasks:\n"
         "  - {name: right_hand, type: cartesian_position, frame: r_hand_dh_frame, target: " + at(0.35, -0.15, 0.70) +
         ", kp: 70, kd: 110}\n"
         "  - {name: right_elbow, type: cartesian_position, frame: r_elbow_1, target: " + at(0.24, -0.23, 0.70) +
         ", kp: 40, kd: 90}\n"
         "  - {name: posture, type: posture, target_deg: [0, 0, 0, 0, 30, 0, 45, 0, 0, 0, -20, 30, 0, 45, 0, 0, 0],\n"
         "     kp: 40, kd: 90}\n"
         "obstacles:\n"
         "  - {name: wall, type: box, center: " + at(0.25, -0.068, 0.725) + ", half_extents: [0.005, 0.11, 0.275]}\n"
         "constraints:\n"
         "  aggregation: integral\n"
         "  torque: {limits: [36, 80, 80, 84, 84, 34, 20, 0.45, 0.65, 0.65, 84, 84, 34, 20, 0.45, 0.65, 0.65]}\n"
         "  obstacle_distance: {check_points: [r_upper_arm, r_elbow_1, r_wrist_1, r_hand_dh_frame, head], clearance: 0.01}\n"
         "fitness:\n"
         "  terms:\n"
         "    - {type: tracking, task: right_hand, norm: l2, weight: 0.5, clip: 120, scale: 120}\n"
         "    - {type: effort, weight: 0.5, clip: 3.5e5, scale: 3.5e5}\n"
         "episode: {duration: 20, dt: 0.001, stop_at_first_violation: false}\n"
         "optimizer: {start: [0, 0, 0, 0, 0, 3, 3, 3, 3, 3, 0, 0, 0, 0, 0]}\n";
}

TEST(IcubWorldFrame, E1InTheSoleFrameGivesTheRolloutOfTheHandConvertedE1) {
  if (!std::filesystem::exists(test::icub_dir() + "/model.urdf"))
    GTEST_SKIP() << "no iCub model at " << test::icub_dir() << " (../shared/real-models/icub is absent)";
  const ScenarioModel sole(parse_scenario(e1_text(true), "e1_sole.yaml", "/"));
  const ScenarioModel root(parse_scenario(e1_text(false), "e1_root.yaml", "/"));
  ASSERT_EQ(sole.constraint_count(), 73);  // docs/PAPER.md §6.3
  // The resolved base is the inverse of the rule: l_sole at q0 sits at
  // (0.007282, -0.070175, -0.619438) in the root frame, turned 180° about z.
  const Pose sole_in_root = sole.robot().base_pose().inverse();
  // The rule's offsets are the exact ones rounded to 1e-6 m: each within half a unit.
  EXPECT_LT((sole_in_root.translation_m - Eigen::Vector3d(0.007282, -0.070175, -0.619438)).cwiseAbs().maxCoeff(), 5e-7);
  EXPECT_LT((sole_in_root.rotation - Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ()).toRotationMatrix())
                .norm(), 1e-9);

  Rollout a(sole), b(root);
  RolloutOptions options;
  options.record_stride = 100;
  const Eigen::VectorXd params = sole.scenario().optimizer.start;
  const RolloutResult x = a.run(params, options), y = b.run(params, options);
  ASSERT_FALSE(x.diverged) << x.status;
  ASSERT_EQ(x.steps, y.steps);
  ASSERT_EQ(x.series.rows(), y.series.rows());
  const std::size_t q0 = x.series.column("q_torso_pitch");
  double worst_q = 0.0;
  for (std::size_t r = 0; r < x.series.rows(); ++r)
    for (std::size_t j = 0; j < 17; ++j)
      worst_q = std::max(worst_q, std::abs(x.series.at(r, q0 + j) - y.series.at(r, q0 + j)));
  // Targets and wall differ by at most 0.5e-6 m per axis between the two
  // files; over 20 s that moves the joints by a few 1e-6 rad (measured
  // 2.6e-6), and φ and the summed violations by a few parts in 1e6.
  EXPECT_LT(worst_q, 1e-5) << "rad";
  EXPECT_NEAR(x.fitness, y.fitness, 1e-5 * std::abs(y.fitness));
  ASSERT_EQ(x.constraints.size(), y.constraints.size());
  for (std::size_t i = 0; i < x.constraints.size(); ++i)
    EXPECT_NEAR(x.constraints[i], y.constraints[i], 1e-4 * (1 + std::abs(y.constraints[i]))) << sole.constraint_names()[i];
  std::cout << "E1 sole-frame vs hand-converted: max |dq| = " << worst_q << " rad, phi = " << x.fitness << " vs "
            << y.fitness << "\n";
}

}  // namespace
}  // namespace safeprio::engine
