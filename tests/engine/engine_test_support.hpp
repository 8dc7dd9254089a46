// Shared helpers for the engine tests: temporary URDF files and test models.
#pragma once

#include "safeprio/engine/model/urdf_loader.hpp"

#include <Eigen/Core>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <unistd.h>

namespace safeprio::engine::test {

inline std::string temp_dir() {
  const std::string dir = std::string(SAFEPRIO_BINARY_DIR) + "/engine_test_files";
  std::filesystem::create_directories(dir);
  return dir;
}

/// Writes `content` to a file in the test folder and returns its path. The
/// rename makes it atomic: ctest may run tests writing the same file at once.
inline std::string write_file(const std::string& name, const std::string& content) {
  const std::string path = temp_dir() + "/" + name;
  const std::string scratch = path + ".tmp" + std::to_string(::getpid());
  std::ofstream(scratch) << content;
  std::filesystem::rename(scratch, path);
  return path;
}

inline std::string lwr_urdf() { return std::string(SAFEPRIO_SOURCE_DIR) + "/assets/robots/kuka_lwr4/kuka_lwr4.urdf"; }

inline std::string icub_dir() { return std::string(SAFEPRIO_SOURCE_DIR) + "/../shared/real-models/icub"; }

inline Eigen::VectorXd random_vector(std::mt19937& rng, int n, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = u(rng);
  return v;
}

// Planar double pendulum in the x-z plane: links along their local x, joints
// about −y (so positive angles lift the links), gravity −z. The inertial
// frames are rotated about y, which keeps I_yy the moment about the joint axis.
namespace pendulum {
constexpr double kM1 = 1.3, kM2 = 0.7, kL1 = 0.55, kC1 = 0.3, kC2 = 0.2, kI1 = 0.021, kI2 = 0.008, kG = 9.81;

inline std::string double_pendulum_urdf() {
  auto num = [](double x) { return std::to_string(x); };
  return R"(<?xml version="1.0"?>
<robot name="double_pendulum">
  <link name="world_link"/>
  <joint name="shoulder" type="continuous">
    <parent link="world_link"/><child link="upper"/>
    <origin xyz="0 0 1" rpy="0 0 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="upper">
    <inertial><origin xyz=")" + num(kC1) + R"( 0 0" rpy="0 0.4 0"/><mass value=")" + num(kM1) + R"("/>
      <inertia ixx="0.002" ixy="0" ixz="0.0005" iyy=")" + num(kI1) + R"(" iyz="0" izz="0.02"/></inertial>
  </link>
  <joint name="elbow" type="continuous">
    <parent link="upper"/><child link="lower"/>
    <origin xyz=")" + num(kL1) + R"( 0 0" rpy="0 0 0"/><axis xyz="0 -2 0"/>
  </joint>
  <link name="lower">
    <inertial><origin xyz=")" + num(kC2) + R"( 0 0" rpy="0 -0.3 0"/><mass value=")" + num(kM2) + R"("/>
      <inertia ixx="0.001" ixy="0" ixz="-0.0002" iyy=")" + num(kI2) + R"(" iyz="0" izz="0.0075"/></inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="lower"/><child link="tip"/><origin xyz="0.4 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
)";
}
}  // namespace pendulum

inline RobotModel double_pendulum() {
  return load_urdf(write_file("double_pendulum.urdf", pendulum::double_pendulum_urdf()));
}

/// A tree that exercises every loader feature at once: an oblique,
/// non-unit revolute axis, a prismatic joint, a continuous joint, two
/// branches, a rotated inertial frame, a massive link merged through a fixed
/// joint, massless frame links and a locked joint.
inline const char* kBranchyUrdf = R"(<?xml version="1.0"?>
<robot name="branchy">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0.05 -0.02 0.3" rpy="0.1 -0.2 0.3"/>
    <axis xyz="0.3 0.5 0.8"/>
    <limit lower="-2" upper="2" velocity="3" effort="50"/>
  </joint>
  <link name="l1">
    <inertial>
      <origin xyz="0.1 0.02 -0.03" rpy="0.4 0.2 -0.7"/>
      <mass value="2.0"/>
      <inertia ixx="0.03" ixy="0.001" ixz="-0.002" iyy="0.02" iyz="0.0015" izz="0.025"/>
    </inertial>
  </link>
  <joint name="j2" type="prismatic">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0.3 0 0" rpy="0 0.5 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.2" upper="0.2" velocity="1" effort="100"/>
  </joint>
  <link name="l2">
    <inertial>
      <origin xyz="0.05 0 0.01" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.005"/>
    </inertial>
  </link>
  <joint name="l2_plate_joint" type="fixed">
    <parent link="l2"/><child link="l2_plate"/>
    <origin xyz="0.1 0.05 0" rpy="0.3 0 0.2"/>
  </joint>
  <link name="l2_plate">
    <inertial>
      <origin xyz="0 0.02 0" rpy="0.1 0.2 0.3"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0.0001" ixz="0" iyy="0.0012" iyz="0" izz="0.0015"/>
    </inertial>
  </link>
  <joint name="j3" type="continuous">
    <parent link="l2_plate"/><child link="l3"/>
    <origin xyz="0.2 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="l3">
    <inertial>
      <origin xyz="0.12 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/>
    </inertial>
  </link>
  <joint name="j5" type="revolute">
    <parent link="l3"/><child link="l5"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="10"/>
  </joint>
  <link name="l5">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0003"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="l5"/><child link="tool"/>
    <origin xyz="0.1 0.01 0" rpy="0 0 0"/>
  </joint>
  <link name="tool"/>
  <joint name="j4" type="revolute">
    <parent link="l1"/><child link="l4"/>
    <origin xyz="0 0.2 0" rpy="-0.3 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-2" upper="2" velocity="3" effort="50"/>
  </joint>
  <link name="l4">
    <inertial>
      <origin xyz="0 0.1 0" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.003"/>
    </inertial>
  </link>
</robot>
)";

/// The branchy tree with j5 locked at 0.4 rad: 4 DOF (j1, j2, j3, j4).
inline RobotModel branchy_model() {
  LoadOptions options;
  options.actuated_joints = {"j1", "j2", "j3", "j4"};
  options.locked_positions = {{"j5", 0.4}};
  return load_urdf(write_file("branchy.urdf", kBranchyUrdf), options);
}

}  // namespace safeprio::engine::test
