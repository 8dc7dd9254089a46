// `safeprio model` through the real executable: JSON output and exit codes.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <string>
#include <sys/wait.h>

#include "common/command_run.hpp"
#include "engine/engine_test_support.hpp"

namespace safeprio::engine {
namespace {

using CommandResult = safeprio::test::CommandRun;
CommandResult run_model(const std::string& arguments) { return safeprio::test::run_safeprio("model " + arguments); }

TEST(CmdModel, JsonHasTheDocumentedKeysAndTheLwrStartPose) {
  const CommandResult r =
      run_model(test::lwr_urdf() + " --json --q 0,1.5707963267948966,0,-1.5707963267948966,0,1.5707963267948966,0");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto json = nlohmann::json::parse(r.output);
  EXPECT_EQ(json["dof"], 7);
  EXPECT_EQ(json["joint_names"].size(), 7u);
  EXPECT_EQ(json["M"].size(), 7u);
  EXPECT_EQ(json["bias"].size(), 7u);
  bool found = false;
  for (const auto& link : json["links"]) {
    if (link["name"] != "ee") continue;
    found = true;
    EXPECT_NEAR(link["position"][0].get<double>(), 0.5518, 1e-9);
    EXPECT_NEAR(link["position"][2].get<double>(), 0.70, 1e-9);
    EXPECT_EQ(link["jacobian"].size(), 3u);
    EXPECT_EQ(link["jacobian"][0].size(), 7u);
  }
  EXPECT_TRUE(found);
}

TEST(CmdModel, SelectedJointsBecomeTheDof) {
  const CommandResult r = run_model(test::lwr_urdf() + " --json --joints joint_2,joint_4");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto json = nlohmann::json::parse(r.output);
  EXPECT_EQ(json["dof"], 2);
  EXPECT_EQ(json["joint_names"][1], "joint_4");
}

void expect_bad_input(const std::string& arguments, const std::string& expected_text) {
  const CommandResult r = run_model(arguments);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(expected_text), std::string::npos) << r.output;
}

TEST(CmdModel, BadInputExitsWithCodeTwoAndAMessage) {
  const std::string lwr = test::lwr_urdf();
  expect_bad_input(lwr + " --q 0,0,nan,0,0,0,0", "--q: value 3 ('nan') is not a finite number");
  expect_bad_input(lwr + " --q 0,0", "--q: 2 values given, the model has 7 joints");
  expect_bad_input(lwr + " --joints joint_9", "joint 'joint_9'");
  expect_bad_input(test::write_file("malformed.urdf", "<robot name='x'><link name='a'>"), "malformed.urdf");
  const std::string mesh_robot = R"(<robot name="m"><link name="base"><collision><geometry>
      <mesh filename="package://missing_pkg/m.stl"/></geometry></collision></link></robot>)";
  expect_bad_input(test::write_file("unresolved.urdf", mesh_robot), "package 'missing_pkg'");
  const std::string negative = R"(<robot name="m"><link name="base"/>
      <joint name="j" type="continuous"><parent link="base"/><child link="a"/></joint>
      <link name="a"><inertial><mass value="-2"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>)";
  expect_bad_input(test::write_file("negative.urdf", negative), "link 'a' <inertial>: mass");
  expect_bad_input("/nonexistent.urdf", "/nonexistent.urdf");
}

// A two-link arm whose second body is not physical, and whose first joint
// lies 0.9 m above the base's box.
constexpr const char* kCheckRobot = R"(<robot name="check">
  <link name="base"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><origin xyz="0 0 0.95"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0 0.3"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.001" iyy="0.001" izz="0.004" ixy="0" ixz="0" iyz="0"/></inertial></link>
</robot>)";

TEST(CmdModel, InertiaPolicyAndCheck) {
  const std::string path = test::write_file("check_robot.urdf", kCheckRobot);
  expect_bad_input(path, "body of joint 'j2' (links 'b'): the merged inertia violates the triangle inequality");
  expect_bad_input(path, "--inertia repair");
  expect_bad_input(path + " --inertia lenient", "--inertia");
  const CommandResult repaired = run_model(path + " --inertia repair --check");
  ASSERT_EQ(repaired.exit_code, 0) << repaired.output;
  EXPECT_NE(repaired.output.find("repaired: body of joint 'j2' (links 'b'): principal moments 0.001, 0.001, 0.004 -> "
                                 "0.002, 0.002, 0.004"),
            std::string::npos)
      << repaired.output;
  EXPECT_NE(repaired.output.find("1 joints checked, largest gap 900.0 mm, 1 beyond 50.0 mm"), std::string::npos)
      << repaired.output;
  EXPECT_NE(repaired.output.find("FAR joint 'j1': 900.0 mm from link 'base', link 'a' has no shapes"),
            std::string::npos)
      << repaired.output;
  const CommandResult warned = run_model(path + " --inertia warn --json");
  ASSERT_EQ(warned.exit_code, 0) << warned.output;
  const auto json = nlohmann::json::parse(warned.output);
  ASSERT_EQ(json["load_report"]["ignored"].size(), 1u);
  EXPECT_NE(json["load_report"]["ignored"][0].get<std::string>().find("simulated as given"), std::string::npos);
  // M22 keeps the given tensor: iyy + m·0 (the COM is on the axis).
  EXPECT_NEAR(json["M"][1][1].get<double>(), 0.001, 1e-15);
}

}  // namespace
}  // namespace safeprio::engine
