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

}  // namespace
}  // namespace safeprio::engine
