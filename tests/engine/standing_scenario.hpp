// A standing whole-body iCub as a scenario text (the rollout tests): both
// soles on the ground, a right-hand task, a CoM task and the posture.
#pragma once

#include "safeprio/engine/rollout/rollout.hpp"

#include <cmath>
#include <string>

#include "engine/scenario_support.hpp"

namespace safeprio::engine::testing {

inline std::string list(const Eigen::VectorXd& x) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < x.size(); ++i) s += (i ? ", " : "") + std::to_string(x[i]);
  return s + "]";
}

// Legs and torso straight, the arms a little out (shoulder roll 0.3 rad)
// and bent (elbows 0.5 rad; their lower limit is 0.26), a right-hand task,
// a CoM task and the posture at q0, gains kp (s⁻²) with kd = 2 √kp.
// `constraints`: the extra entries of the constraints mapping (", balance: …").
inline std::string standing_text(double hand_kp, const Eigen::Vector3d& hand_target, const Eigen::Vector3d& com_target,
                                 const std::string& duration_s, const std::string& constraints = "",
                                 double com_kp = 10.0) {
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
         "  - {name: com, type: center_of_mass, target: " + list(com_target) + ", " + gains(com_kp) + "}\n"
         "  - {name: posture, type: posture, target: " + zeros + ", " + gains(10) + "}\n"
         "priorities: {rbf_per_task: 2}\n"
         "constraints: {joint_position: true, torque: false" + constraints + "}\n"
         "fitness:\n  terms:\n    - {type: tracking, task: right_hand, norm: l2}\n"
         "episode: {duration: " + duration_s + ", dt: 0.001}\n";
}

// The right hand and the CoM at the seated start (one gravity-compensated step).
inline void start_of(Eigen::Vector3d& hand, Eigen::Vector3d& com) {
  const ScenarioModel model(parse_text(standing_text(10, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), "0.001")));
  Rollout rollout(model);
  rollout.run_fixed_alpha(Eigen::Vector3d::Zero());
  DynamicsWorkspace ws = rollout.world().kinematics();
  hand = point_position(ws, model.robot().point("r_hand_dh_frame"));
  Eigen::Vector3d v, a;
  Eigen::Matrix<double, 3, Eigen::Dynamic> jacobian(3, 6 + model.dof());
  center_of_mass_kinematics_floating(model.robot(), ws, com, v, jacobian, a);
}

}  // namespace safeprio::engine::testing
