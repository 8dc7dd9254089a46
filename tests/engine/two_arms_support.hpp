// A toy robot for the link-geometry tests: a fixed torso box and two planar
// 2-link arms whose links are boxes (0.4 m long along their x axis, 0.04 m
// square), shoulders at y = ±0.3 m, every joint about z (gravity does no
// work on them). At q = 0 both arms point along +x.
#pragma once

#include "engine/engine_test_support.hpp"

#include <string>

namespace safeprio::engine::test {

inline std::string two_arms_urdf() {
  auto arm = [](const std::string& side, const std::string& y) {
    auto link = [](const std::string& name) {
      return R"(  <link name=")" + name + R"(">
    <inertial><origin xyz="0.2 0 0"/><mass value="1"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0135" iyz="0" izz="0.0135"/></inertial>
    <collision><origin xyz="0.2 0 0"/><geometry><box size="0.4 0.04 0.04"/></geometry></collision>
  </link>
)";
    };
    return R"(  <joint name=")" + side + R"(_shoulder" type="revolute">
    <parent link="torso"/><child link=")" + side + R"(_upper"/><origin xyz="0 )" + y + R"( 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="10"/>
  </joint>
)" + link(side + "_upper") + R"(  <joint name=")" + side + R"(_elbow" type="revolute">
    <parent link=")" + side + R"(_upper"/><child link=")" + side + R"(_fore"/><origin xyz="0.4 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="10"/>
  </joint>
)" + link(side + "_fore") + R"(  <joint name=")" + side + R"(_tip_joint" type="fixed">
    <parent link=")" + side + R"(_fore"/><child link=")" + side + R"(_tip"/><origin xyz="0.4 0 0"/>
  </joint>
  <link name=")" + side + R"(_tip"/>
)";
  };
  return R"(<?xml version="1.0"?>
<robot name="two_arms">
  <link name="torso">
    <inertial><mass value="5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="-0.1 0 0"/><geometry><box size="0.1 0.4 0.1"/></geometry></collision>
  </link>
)" + arm("l", "0.3") + arm("r", "-0.3") + "</robot>\n";
}

/// The URDF written to the test folder; its path.
inline std::string two_arms_file() { return write_file("two_arms.urdf", two_arms_urdf()); }

/// A scenario of the toy robot: joint order l_shoulder, l_elbow,
/// r_shoulder, r_elbow; one posture task (kp 40, kd `kd`) from `q0_deg` to
/// `target_deg`; `obstacles` and `obstacle_distance` are YAML text spliced
/// into their sections.
inline std::string two_arms_scenario(const std::string& target_deg, const std::string& obstacles,
                                     const std::string& obstacle_distance, const std::string& aggregation = "integral",
                                     const std::string& kd = "15", const std::string& q0_deg = "[0, 0, 0, 0]") {
  return "name: two_arms\n"
         "robot:\n  urdf: " + two_arms_file() + "\n"
         "  actuated_joints: [l_shoulder, l_elbow, r_shoulder, r_elbow]\n"
         "initial_state:\n  q_deg: " + q0_deg + "\n"
         "tasks:\n  - {name: posture, type: posture, target_deg: " + target_deg + ", kp: 40, kd: " + kd + "}\n"
         "priorities: {rbf_per_task: 2}\n"
         "obstacles:\n" + obstacles +
         "constraints:\n  aggregation: " + aggregation + "\n  obstacle_distance:\n" + obstacle_distance +
         "fitness:\n  terms:\n    - {type: effort, weight: 1, scale: 1000}\n"
         "episode: {duration: 3, dt: 0.001}\n"
         "optimizer: {start: [14, 14]}\n";
}

}  // namespace safeprio::engine::test
