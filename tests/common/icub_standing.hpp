// The whole-body iCub standing on its two soles (assets/robots/icub, floating
// base, docs/SCENARIOS.md "Standing") as scenario text: a right hand reach and
// a posture task, arms slightly out and elbows bent at q0, for the report tests.
#pragma once

#include <string>

namespace safeprio::test {

// `constraints` is added to constraints' map, e.g. ", balance: {com_margin: 0.02}".
inline std::string icub_standing_text(const std::string& source_dir, const std::string& duration_s,
                                      const std::string& constraints = "") {
  std::string q0 = "[0";
  for (int i = 1; i < 29; ++i) q0 += (i == 16 || i == 23) ? ", 0.3" : (i == 18 || i == 25) ? ", 0.5" : ", 0";
  q0 += "]";  // the 29 joints; 16 / 23 the shoulder rolls, 18 / 25 the elbows
  return "name: standing_report\nrobot:\n  urdf: " + source_dir + "/assets/robots/icub/icub.urdf\n"
         "  base: floating\ncontacts:\n  friction: 1.0\n  ground_height: 0.0\n  feet:\n"
         "    - {frame: r_sole_contact, size: [0.1989, 0.098, 0.0105]}\n"
         "    - {frame: l_sole_contact, size: [0.1989, 0.098, 0.0105]}\n"
         "initial_state:\n  q: " + q0 + "\n"
         "tasks:\n  - {name: hand, type: cartesian_position, frame: r_hand_dh_frame, target: [0.1, -0.15, 0.9], kp: 10, "
         "kd: 6}\n  - {name: posture, type: posture, target: " + q0 + ", kp: 10, kd: 6}\n"
         "priorities: {rbf_per_task: 2}\nconstraints: {joint_position: true, torque: false" + constraints + "}\n"
         "fitness:\n  terms:\n    - {type: tracking, task: hand, norm: l2}\n"
         "episode: {duration: " + duration_s + ", dt: 0.001}\n";
}

}  // namespace safeprio::test
