// Loading: merging, rotated inertial frames, locking, package resolution and
// every kind of bad input (an exception naming the file and the element).
#include "safeprio/engine/model/urdf_loader.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cstdlib>

#include "engine/engine_test_support.hpp"

namespace safeprio::engine {
namespace {

TEST(UrdfLoader, MergesFixedLinksAndRotatesInertialFrames) {
  const RobotModel model = test::branchy_model();
  ASSERT_EQ(model.dof(), 4);
  EXPECT_EQ(model.joint_names(), (std::vector<std::string>{"j1", "j2", "j3", "j4"}));
  // l2 and l2_plate are one body; their merged mass and COM by hand.
  const Body& b2 = model.body(model.joint_index("j2"));
  EXPECT_DOUBLE_EQ(b2.mass.mass_kg, 1.2 + 0.5);
  const Eigen::Matrix3d plate_rotation = (Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()) *
                                          Eigen::AngleAxisd(0.0, Eigen::Vector3d::UnitY()) *
                                          Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX())).toRotationMatrix();
  const Eigen::Vector3d plate_com = Eigen::Vector3d(0.1, 0.05, 0) + plate_rotation * Eigen::Vector3d(0, 0.02, 0);
  const Eigen::Vector3d com = (1.2 * Eigen::Vector3d(0.05, 0, 0.01) + 0.5 * plate_com) / 1.7;
  EXPECT_LT((b2.mass.com_m - com).norm(), 1e-12);
  // l3 and l5 (locked) are one body.
  EXPECT_DOUBLE_EQ(model.body(model.joint_index("j3")).mass.mass_kg, 0.8 + 0.3);
  ASSERT_EQ(model.locked_joints().size(), 1u);
  EXPECT_EQ(model.locked_joints()[0].position, 0.4);
  // l1's inertial frame is rotated by rpy (0.4, 0.2, −0.7): the body tensor is R I Rᵀ.
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(-0.7, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX())).toRotationMatrix();
  Eigen::Matrix3d inertia;
  inertia << 0.03, 0.001, -0.002, 0.001, 0.02, 0.0015, -0.002, 0.0015, 0.025;
  EXPECT_LT((model.body(0).mass.inertia_kgm2 - r * inertia * r.transpose()).norm(), 1e-15);
  // Axes are normalized; massless frames survive as links.
  EXPECT_NEAR(model.body(0).axis.norm(), 1.0, 1e-15);
  EXPECT_TRUE(model.has_link("tool"));
  EXPECT_EQ(model.links()[static_cast<std::size_t>(model.link_index("tool"))].body, model.joint_index("j3"));
  // Continuous joints have no position limits.
  EXPECT_TRUE(std::isinf(model.body(model.joint_index("j3")).limits.upper));
}

TEST(UrdfLoader, NamedPointsAndLookups) {
  RobotModel model = test::branchy_model();
  model.add_point("probe", "tool", {0.0, 0.0, 0.05});
  const BodyPoint probe = model.point("probe");
  EXPECT_EQ(probe.body, model.joint_index("j3"));
  EXPECT_THROW(model.add_point("probe", "tool", {0, 0, 0}), std::invalid_argument);
  EXPECT_THROW(model.add_point("x", "no_such_link", {0, 0, 0}), std::invalid_argument);
  EXPECT_THROW(model.point("nowhere"), std::invalid_argument);
  EXPECT_THROW(model.joint_index("j5"), std::invalid_argument);  // locked, not actuated
}

constexpr const char* kMeshRobot = R"(<?xml version="1.0"?>
<robot name="meshy">
  <link name="base">
    <collision><geometry><mesh filename="MESH" scale="2 2 2"/></geometry></collision>
  </link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <link name="arm">
    <inertial><mass value="1"/><origin xyz="0.1 0 0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><box size="0.2 0.1 0.1"/></geometry></collision>
  </link>
</robot>
)";

std::string with_mesh(const std::string& uri) {
  std::string xml = kMeshRobot;
  xml.replace(xml.find("MESH"), 4, uri);
  return xml;
}

TEST(UrdfLoader, ResolvesPackagesRelativePathsAndScale) {
  const std::string meshes = std::string(SAFEPRIO_SOURCE_DIR) + "/assets/robots/kuka_lwr4";
  LoadOptions options;
  options.use_environment = false;
  options.packages["lwr"] = meshes;
  const RobotModel by_package =
      load_urdf(test::write_file("pkg.urdf", with_mesh("package://lwr/meshes/link_3.stl")), options);
  ASSERT_EQ(by_package.base_shapes().size(), 1u);
  double max_z = 0.0;
  for (const auto& v : by_package.base_shapes()[0].vertices_m) max_z = std::max(max_z, v.z());
  EXPECT_NEAR(max_z, 0.40, 1e-6);  // 0.20 m mesh × scale 2
  // Relative to the URDF's folder.
  const RobotModel relative = load_urdf_string(with_mesh("meshes/link_3.stl"), "inline", meshes, options);
  EXPECT_EQ(relative.base_shapes()[0].vertices_m.size(), 48u);
  // Through the environment, ROS style (DIR/NAME) and NAME=DIR.
  LoadOptions from_env;
  ::setenv("SAFEPRIO_PACKAGE_PATH", ("/nonexistent:lwr=" + meshes).c_str(), 1);
  EXPECT_NO_THROW(load_urdf(test::write_file("pkg.urdf", with_mesh("package://lwr/meshes/link_3.stl")), from_env));
  ::setenv("SAFEPRIO_PACKAGE_PATH", (std::string(SAFEPRIO_SOURCE_DIR) + "/assets/robots").c_str(), 1);
  EXPECT_NO_THROW(
      load_urdf(test::write_file("pkg.urdf", with_mesh("package://kuka_lwr4/meshes/link_3.stl")), from_env));
  ::unsetenv("SAFEPRIO_PACKAGE_PATH");
  EXPECT_EQ(parse_package_option("iCub=/a/b"), (std::pair<std::string, std::string>{"iCub", "/a/b"}));
  EXPECT_THROW(parse_package_option("iCub"), std::invalid_argument);
}

// Every bad input: a ModelError whose message names the file and `element`.
void expect_error(const std::string& xml, const std::string& element, const LoadOptions& options = {}) {
  const std::string path = test::write_file("bad.urdf", xml);
  try {
    load_urdf(path, options);
    ADD_FAILURE() << "no error for " << element;
  } catch (const ModelError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find(element), std::string::npos) << message;
  }
}

std::string replaced(std::string xml, const std::string& from, const std::string& to) {
  xml.replace(xml.find(from), from.size(), to);
  return xml;
}

TEST(UrdfLoader, BadInputNamesTheFileAndTheElement) {
  const std::string good =
      with_mesh(std::string(SAFEPRIO_SOURCE_DIR) + "/assets/robots/kuka_lwr4/meshes/link_3.stl");
  LoadOptions no_env;
  no_env.use_environment = false;
  expect_error("<robot name='x'><link name='a'></robot>", "not a valid URDF");
  expect_error(with_mesh("meshes/no_such_mesh.stl"), "link 'base'");
  expect_error(with_mesh("meshes/no_such_mesh.stl"), "no_such_mesh.stl");
  expect_error(with_mesh("package://nowhere/m.stl"), "package 'nowhere'", no_env);
  expect_error(replaced(good, "type=\"revolute\"", "type=\"helical\""), "Joint [j] has no known type [helical]");
  expect_error(replaced(good, "type=\"revolute\"", "type=\"floating\""), "joint 'j' has type 'floating'");
  expect_error(replaced(good, "<mass value=\"1\"/>", "<mass value=\"-1\"/>"), "link 'arm' <inertial>: mass");
  expect_error(replaced(good, "ixx=\"0.01\"", "ixx=\"0.05\""), "body of joint 'j' (links 'arm'): the merged inertia violates the triangle");
  LoadOptions unknown_joint;
  unknown_joint.actuated_joints = {"elbow"};
  expect_error(good, "joint 'elbow'", unknown_joint);
  // A moving body without mass would freeze Bullet's articulated-body recursion.
  expect_error(replaced(good, "<inertial><mass value=\"1\"/><origin xyz=\"0.1 0 0\"/><inertia ixx=\"0.01\" iyy=\"0.01\" "
                              "izz=\"0.01\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>",
                        ""),
               "joint 'j' moves no mass");
  try {
    load_urdf("/nonexistent/robot.urdf");
    ADD_FAILURE();
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.urdf"), std::string::npos);
  }
}

}  // namespace
}  // namespace safeprio::engine
