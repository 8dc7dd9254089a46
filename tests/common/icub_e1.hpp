// The paper's iCub experiment E1 (docs/PAPER.md §6.3, §6.5) as scenario text
// for the real iCub description in `dir` (tests read it from
// ../shared/real-models/icub): the world either the left sole (the paper's
// coordinates as printed, robot.world_frame: l_sole) or the root link (every
// coordinate converted by the rule p_root = (0.007282 − x, −0.070175 − y,
// z − 0.619438)). `packages` overrides the iCub package's folder ("none":
// no robot.packages at all).
#pragma once

#include <Eigen/Core>

#include <sstream>
#include <string>

namespace safeprio::test {

inline std::string vec_text(const Eigen::Vector3d& v) {
  std::ostringstream out;
  out.precision(17);
  out << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return out.str();
}

// E1 with the world either the left sole (paper coordinates) or the root.
inline std::string icub_e1_text(const std::string& dir, bool world_is_sole, const std::string& packages = "") {
  auto at = [&](double x, double y, double z) {
    return vec_text(world_is_sole ? Eigen::Vector3d(x, y, z) : Eigen::Vector3d(0.007282 - x, -0.070175 - y, z - 0.619438));
  };
  // The wall of docs/PAPER.md §6.2: x = 0.25 ± 0.005, y in [-0.178, 0.042], z in [0.45, 1.0].
  return "name: icub_e1\n"
         "robot:\n"
         "  urdf: " + dir + "/model.urdf\n" +
         (packages == "none" ? std::string() : "  packages: {iCub: " + (packages.empty() ? dir : packages) + "}\n") +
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

}  // namespace safeprio::test
