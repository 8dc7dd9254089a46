// The report's robot is the rollouts' robot: config.yaml's robot.packages
// (relative to config.yaml), then the command line's packages, then the
// environment; its base pose places the meshes in the world.
#include "safeprio/reports/model_geometry.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cstdlib>
#include <numbers>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace safeprio::reports {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  return text;
}

// A run directory whose robot is the LWR with its meshes behind
// package://lwr_meshes/ and whose config.yaml is RB1 with `robot_extra`.
fs::path dir_of(const std::string& name) { return fs::path(SAFEPRIO_BINARY_DIR) / "test_output" / "reports" / name; }

fs::path run_dir(const std::string& name, const std::string& robot_extra) {
  const fs::path dir = dir_of(name);
  fs::remove_all(dir);
  fs::create_directories(dir / "robot");
  const fs::path lwr = fs::path(SAFEPRIO_SOURCE_DIR) / "assets/robots/kuka_lwr4";
  std::ofstream(dir / "robot/lwr.urdf")
      << replaced(read(lwr / "kuka_lwr4.urdf"), "filename=\"meshes/", "filename=\"package://lwr_meshes/meshes/");
  std::string config = read(fs::path(SAFEPRIO_SOURCE_DIR) / "assets/scenarios/rb1.yaml");
  config = replaced(config, "urdf: ../robots/kuka_lwr4/kuka_lwr4.urdf", "urdf: robot/lwr.urdf\n" + robot_extra);
  std::ofstream(dir / "config.yaml") << config;
  return dir;
}

std::string relative_lwr(const fs::path& dir) {
  return fs::relative(fs::path(SAFEPRIO_SOURCE_DIR) / "assets/robots/kuka_lwr4", dir).string();
}

TEST(RobotGeometryFor, UsesTheScenariosPackagesRelativeToConfigYaml) {
  ::unsetenv("SAFEPRIO_PACKAGE_PATH");
  ::unsetenv("ROS_PACKAGE_PATH");
  const fs::path bare = run_dir("geometry_bare", "");
  std::string why_not;
  EXPECT_EQ(robot_geometry_for(load_run(bare), why_not), nullptr);
  EXPECT_THAT(why_not, ::testing::AllOf(HasSubstr("package 'lwr_meshes' of URI"), HasSubstr("is not known")));

  const fs::path dir = run_dir("geometry_packages", "  packages: {lwr_meshes: " + relative_lwr(dir_of("geometry_packages")) + "}");
  why_not.clear();
  const auto robot = robot_geometry_for(load_run(dir), why_not);
  ASSERT_NE(robot, nullptr) << why_not;
  EXPECT_EQ(robot->joint_names().size(), 7u);
  EXPECT_GE(robot->meshes(Eigen::VectorXd::Zero(7)).size(), 8u);  // base and seven links

  // The command line's packages serve when the scenario has none.
  why_not.clear();
  const auto from_cli = robot_geometry_for(load_run(bare), why_not, {{"lwr_meshes", (fs::path(SAFEPRIO_SOURCE_DIR) / "assets/robots/kuka_lwr4").string()}});
  EXPECT_NE(from_cli, nullptr) << why_not;
}

TEST(RobotGeometryFor, MeshesStandWhereTheBasePoseSaysInTheWorld) {
  const fs::path plain = run_dir("geometry_plain", "  packages: {lwr_meshes: " + relative_lwr(dir_of("geometry_plain")) + "}");
  const fs::path moved = run_dir("geometry_moved", "  packages: {lwr_meshes: " + relative_lwr(dir_of("geometry_moved")) +
                                                       "}\n  base: {xyz: [1, 2, 0.5], rpy_deg: [0, 0, 90]}");
  std::string why_not;
  const auto a = robot_geometry_for(load_run(plain), why_not);
  const auto b = robot_geometry_for(load_run(moved), why_not);
  ASSERT_TRUE(a && b) << why_not;
  Eigen::VectorXd q(7);
  q << 0.1, 1.2, -0.3, -1.1, 0.4, 0.9, 0.2;
  const auto ma = a->meshes(q), mb = b->meshes(q);
  ASSERT_EQ(ma.size(), mb.size());
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.translation() = Eigen::Vector3d(1, 2, 0.5);
  for (std::size_t i = 0; i < ma.size(); ++i)
    EXPECT_LT(((t * ma[i].pose).matrix() - mb[i].pose.matrix()).norm(), 1e-12) << i;
}

}  // namespace
}  // namespace safeprio::reports
