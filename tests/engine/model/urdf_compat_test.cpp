// Compatibility suite: small but real-shaped URDFs, written here, covering what
// published robot descriptions do (Bullet's zero-mass fixed base, a sensor
// with a non-physical tensor behind a fixed joint, COLLADA up axes and units,
// percent-encoded and file:// paths, ROS package search, mimic joints,
// continuous joints, mesh scale). Each asserts DOF, masses, hull extents and
// dynamics against closed forms.
#include "safeprio/engine/model/urdf_loader.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "engine/engine_test_support.hpp"
#include "safeprio/engine/model/model_report.hpp"
#include "safeprio/engine/model/rigid_body_dynamics.hpp"

namespace safeprio::engine {
namespace {

namespace fs = std::filesystem;

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

std::string compat_dir(const std::string& name) {
  const std::string dir = test::temp_dir() + "/compat/" + name;
  fs::create_directories(dir);
  return dir;
}

void write_text(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream out(path);
  out << text;
  ASSERT_TRUE(out.good()) << path;
}

// An asymmetric box (so that every axis swap shows): corners lo..hi.
std::vector<Eigen::Vector3d> box_corners(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < 8; ++i) {
    out.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
  }
  return out;
}

// The 12 triangles of box_corners' cube.
constexpr int kBoxTriangles[12][3] = {{0, 1, 3}, {0, 3, 2}, {4, 6, 7}, {4, 7, 5}, {0, 4, 5}, {0, 5, 1},
                                      {2, 3, 7}, {2, 7, 6}, {0, 2, 6}, {0, 6, 4}, {1, 5, 7}, {1, 7, 3}};

std::string collada(const std::vector<Eigen::Vector3d>& v, const std::string& up_axis, double meter) {
  std::ostringstream s;
  s << R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="u" meter=")"
    << meter << R"("/><up_axis>)" << up_axis << R"(</up_axis></asset>
  <library_geometries><geometry id="g" name="g"><mesh>
    <source id="g-pos"><float_array id="g-pos-array" count=")"
    << 3 * v.size() << "\">";
  for (const auto& p : v) s << p.x() << ' ' << p.y() << ' ' << p.z() << ' ';
  s << R"(</float_array>
      <technique_common><accessor source="#g-pos-array" count=")"
    << v.size() << R"(" stride="3"><param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common>
    </source>
    <vertices id="g-vtx"><input semantic="POSITION" source="#g-pos"/></vertices>
    <triangles count="12"><input semantic="VERTEX" source="#g-vtx" offset="0"/><p>)";
  for (const auto& t : kBoxTriangles) s << t[0] << ' ' << t[1] << ' ' << t[2] << ' ';
  s << R"(</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n" name="n"><instance_geometry url="#g"/></node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
)";
  return s.str();
}

std::string ascii_stl(const std::vector<Eigen::Vector3d>& v) {
  std::ostringstream s;
  s << "solid box\n";
  for (const auto& t : kBoxTriangles) {
    s << " facet normal 0 0 0\n  outer loop\n";
    for (const int i : t) s << "   vertex " << v[i].x() << ' ' << v[i].y() << ' ' << v[i].z() << "\n";
    s << "  endloop\n endfacet\n";
  }
  s << "endsolid box\n";
  return s.str();
}

struct Extents {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9);
  Eigen::Vector3d hi = Eigen::Vector3d::Constant(-1e9);
};

Extents extents(const std::vector<Eigen::Vector3d>& points) {
  Extents e;
  for (const auto& p : points) {
    e.lo = e.lo.cwiseMin(p);
    e.hi = e.hi.cwiseMax(p);
  }
  return e;
}

void expect_same_extents(const Extents& a, const Extents& b, const std::string& what) {
  EXPECT_LT((a.lo - b.lo).cwiseAbs().maxCoeff(), 1e-7) << what << ": " << a.lo.transpose() << " vs " << b.lo.transpose();
  EXPECT_LT((a.hi - b.hi).cwiseAbs().maxCoeff(), 1e-7) << what << ": " << a.hi.transpose() << " vs " << b.hi.transpose();
}

const std::vector<Eigen::Vector3d> kRaw = box_corners({-0.01, -0.02, 0.0}, {0.03, 0.05, 0.5});

// COLLADA: the unit is applied exactly once and the up axis not at all (as
// RViz and MoveIt read URDF meshes, and as published files rely on: see
// docs/ROBOTS.md); the same vertices as STL (no unit, no axis) are the truth.
TEST(UrdfCompat, ColladaUpAxisAndUnitAreHonouredOnce) {
  const std::string dir = compat_dir("dae");
  write_text(dir + "/box.stl", ascii_stl(kRaw));
  const Extents stl = extents(load_mesh(dir + "/box.stl", Eigen::Vector3d::Ones()).vertices_m);
  expect_same_extents(stl, extents(kRaw), "STL vs raw vertices");

  write_text(dir + "/z_up.dae", collada(kRaw, "Z_UP", 1.0));
  expect_same_extents(extents(load_mesh(dir + "/z_up.dae", Eigen::Vector3d::Ones()).vertices_m), stl, "Z_UP vs STL");

  // Millimetres, declared by <unit meter="0.001">.
  std::vector<Eigen::Vector3d> mm;
  for (const auto& p : kRaw) mm.push_back(1e3 * p);
  write_text(dir + "/z_up_mm.dae", collada(mm, "Z_UP", 0.001));
  expect_same_extents(extents(load_mesh(dir + "/z_up_mm.dae", Eigen::Vector3d::Ones()).vertices_m), stl,
                      "Z_UP in mm vs STL");

  // Y_UP and X_UP (assimp would turn both into its y-up frame).
  write_text(dir + "/y_up.dae", collada(kRaw, "Y_UP", 1.0));
  expect_same_extents(extents(load_mesh(dir + "/y_up.dae", Eigen::Vector3d::Ones()).vertices_m), stl, "Y_UP vs STL");
  write_text(dir + "/x_up_mm.dae", collada(mm, "X_UP", 0.001));
  expect_same_extents(extents(load_mesh(dir + "/x_up_mm.dae", Eigen::Vector3d::Ones()).vertices_m), stl,
                      "X_UP in mm vs STL");

  // URDF scale applies on top, per axis, in the link frame.
  expect_same_extents(extents(load_mesh(dir + "/z_up.dae", Eigen::Vector3d(2.0, 1.0, 0.5)).vertices_m),
                      extents(box_corners({-0.02, -0.02, 0.0}, {0.06, 0.05, 0.25})), "scaled Z_UP");
}

// A two-link arm in the shapes published files take: Bullet's zero-mass base
// with an inertia, a sensor with a non-physical tensor behind a fixed joint on
// each link, a COLLADA (Z_UP) link mesh, a continuous second joint.
constexpr const char* kArm = R"(<?xml version="1.0"?>
<robot name="compat_arm">
  <link name="base">
    <inertial><mass value="0"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.05"/><geometry><box size="0.2 0.2 0.1"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.1"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" velocity="2" effort="50"/></joint>
  <link name="l1">
    <inertial><mass value="2"/><origin xyz="0 0 0.25"/><inertia ixx="0.03" iyy="0.03" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><mesh filename="MESH1"/></geometry></collision>
  </link>
  <joint name="l1_sensor_joint" type="fixed"><parent link="l1"/><child link="l1_sensor"/><origin xyz="0 0 0.5"/></joint>
  <link name="l1_sensor">
    <inertial><mass value="0.01"/><inertia ixx="1e-6" iyy="1e-6" izz="3e-6" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.5"/>
    <axis xyz="0 1 0"/></joint>
  <link name="l2">
    <inertial><mass value="1"/><origin xyz="0 0 0.2"/><inertia ixx="0.012" iyy="0.012" izz="0.0005" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.03" length="0.4"/></geometry></collision>
  </link>
  <joint name="l2_antenna_joint" type="fixed"><parent link="l2"/><child link="l2_antenna"/><origin xyz="0 0 0.2"/></joint>
  <link name="l2_antenna">
    <inertial><mass value="0.005"/><inertia ixx="1e-6" iyy="2e-6" izz="-3.5e-8" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
</robot>
)";

std::string arm_urdf(const std::string& dir) {
  write_text(dir + "/meshes/l1.dae", collada(box_corners({-0.03, -0.03, 0.0}, {0.03, 0.03, 0.5}), "Z_UP", 1.0));
  return test::write_file("compat_arm.urdf", replaced(kArm, "MESH1", dir + "/meshes/l1.dae"));
}

TEST(UrdfCompat, TwoLinkArmMatchesItsClosedForm) {
  LoadOptions options;
  options.check = true;
  const RobotModel model = load_urdf(arm_urdf(compat_dir("arm")), options);
  ASSERT_EQ(model.dof(), 2);
  EXPECT_TRUE(std::isinf(model.body(1).limits.upper));  // continuous
  EXPECT_EQ(model.base_mass().mass_kg, 0.0);            // zero-mass base: its inertia ignored
  EXPECT_NEAR(model.total_mass_kg(), 2.0 + 0.01 + 1.0 + 0.005, 1e-15);
  const LoadReport& report = model.load_report();
  auto mentions = [](const std::vector<std::string>& notes, const std::string& text) {
    for (const auto& n : notes) {
      if (n.find(text) != std::string::npos) return true;
    }
    return false;
  };
  EXPECT_TRUE(mentions(report.ignored, "link 'base' <inertial>: inertia given for zero mass on the fixed base"));
  EXPECT_TRUE(mentions(report.merged, "link 'l1_sensor' alone: inertia violates the triangle inequality"));
  EXPECT_TRUE(mentions(report.merged, "link 'l2_antenna' alone: inertia is not positive semi-definite"));
  EXPECT_TRUE(mentions(report.merged, "'l1_sensor' (fixed joint 'l1_sensor_joint')"));
  EXPECT_TRUE(report.repaired.empty());
  // Every joint origin sits on its parent's shape (the Z_UP mesh included).
  ASSERT_EQ(report.clearances.size(), 4u);  // one per joint
  for (const auto& c : report.clearances) {
    EXPECT_LT(c.parent_distance_m, 1e-9) << c.joint << " on " << c.parent_link;  // (the Z_UP mesh included)
  }
  auto clearance = [&report](const std::string& joint) {
    for (const auto& c : report.clearances) {
      if (c.joint == joint) return c;
    }
    ADD_FAILURE() << "no clearance for " << joint;
    return JointClearance{};
  };
  EXPECT_TRUE(std::isinf(clearance("l1_sensor_joint").child_distance_m));  // l1_sensor has no shapes
  EXPECT_LT(clearance("j2").child_distance_m, 1e-9);                        // j2 at the bottom of l2's cylinder

  // Closed form of the planar arm (both axes y, links along z).
  const double g = 9.81, m1 = 2.0, ms = 0.01, m2 = 1.0 + 0.005, l1 = 0.5, c2 = 0.2;
  const double c1 = (2.0 * 0.25 + ms * 0.5) / (2.0 + ms);
  const double i1 = 0.03 + 2.0 * 0.25 * 0.25 + 1e-6 + ms * 0.5 * 0.5;  // about j1's axis
  const double i2 = 0.012 + 2e-6;                                       // about l2's COM
  const double q1 = 0.7, q2 = -1.1;
  DynamicsWorkspace ws(model);
  forward_kinematics(model, ws, Eigen::Vector2d(q1, q2), Eigen::Vector2d::Zero());
  Eigen::MatrixXd mass(2, 2);
  mass_matrix(model, ws, mass);
  Eigen::VectorXd bias(2);
  bias_forces(model, ws, Eigen::Vector3d(0, 0, -g), bias);
  Eigen::Matrix2d expected;
  expected(1, 1) = i2 + m2 * c2 * c2;
  expected(0, 1) = expected(1, 0) = expected(1, 1) + m2 * l1 * c2 * std::cos(q2);
  expected(0, 0) = i1 + i2 + m2 * (l1 * l1 + c2 * c2 + 2 * l1 * c2 * std::cos(q2));
  EXPECT_LT((mass - expected).cwiseAbs().maxCoeff(), 1e-12) << mass;
  // Rotation about +y tips +z towards +x: height of a point at distance r is r cos q.
  const Eigen::Vector2d gravity(-g * ((m1 + ms) * c1 * std::sin(q1) + m2 * (l1 * std::sin(q1) + c2 * std::sin(q1 + q2))),
                                -g * m2 * c2 * std::sin(q1 + q2));
  EXPECT_LT((bias - gravity).cwiseAbs().maxCoeff(), 1e-12) << bias.transpose();
}

// The merged body itself non-physical: strict refuses naming the body, its
// links and the fix; repair raises the principal moments as documented; warn
// keeps the tensor.
TEST(UrdfCompat, NonPhysicalMergedBodyStrictRepairWarn) {
  const std::string dir = compat_dir("bad_body");
  const std::string xml = replaced(kArm, "ixx=\"0.012\" iyy=\"0.012\" izz=\"0.0005\"", "ixx=\"0.001\" iyy=\"0.001\" izz=\"0.005\"");
  write_text(dir + "/meshes/l1.dae", collada(box_corners({-0.03, -0.03, 0.0}, {0.03, 0.03, 0.5}), "Z_UP", 1.0));
  const std::string path = test::write_file("compat_bad_body.urdf", replaced(xml, "MESH1", dir + "/meshes/l1.dae"));
  try {
    load_urdf(path);
    ADD_FAILURE() << "strict accepted a non-physical body";
  } catch (const ModelError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find("body of joint 'j2' (links 'l2', 'l2_antenna')"), std::string::npos) << message;
    EXPECT_NE(message.find("triangle inequality"), std::string::npos) << message;
    EXPECT_NE(message.find("--inertia repair"), std::string::npos) << message;
  }
  // The merged tensor about l2's COM (the antenna sits on it): diag(0.001 + 1e-6, 0.001 + 2e-6, 0.005 - 3.5e-8).
  const Eigen::Vector3d given(0.001 + 1e-6, 0.001 + 2e-6, 0.005 - 3.5e-8);
  LoadOptions repair;
  repair.inertia = InertiaPolicy::kRepair;
  const RobotModel repaired = load_urdf(path, repair);
  const Eigen::Vector3d principal =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(repaired.body(1).mass.inertia_kgm2).eigenvalues();
  const double deficit = given[2] - given[0] - given[1];
  EXPECT_LT((principal - Eigen::Vector3d(given[0] + deficit / 2, given[1] + deficit / 2, given[2])).norm(), 1e-15);
  EXPECT_NEAR(principal[0] + principal[1], principal[2], 1e-15);
  ASSERT_EQ(repaired.load_report().repaired.size(), 1u);
  EXPECT_NE(repaired.load_report().repaired[0].find("body of joint 'j2'"), std::string::npos);
  LoadOptions warn;
  warn.inertia = InertiaPolicy::kWarn;
  const RobotModel warned = load_urdf(path, warn);
  EXPECT_LT((warned.body(1).mass.inertia_kgm2.diagonal() - given).norm(), 1e-15);
  EXPECT_EQ(warned.load_report().ignored.size(), 2u);  // base zero-mass inertia + the warned body
  EXPECT_EQ(parse_inertia_policy("repair"), InertiaPolicy::kRepair);
  EXPECT_THROW(parse_inertia_policy("lenient"), std::invalid_argument);
}

// A non-physical link in a locked subtree hanging on the base (e.g. the other
// arm when --joints selects one) is never simulated: ignored, not refused.
TEST(UrdfCompat, NonPhysicalLinkOnTheBaseIsIgnored) {
  const std::string dir = compat_dir("locked");
  write_text(dir + "/meshes/l1.dae", collada(box_corners({-0.03, -0.03, 0.0}, {0.03, 0.03, 0.5}), "Z_UP", 1.0));
  const std::string bad_sensor =
      replaced(replaced(kArm, "ixx=\"0.03\" iyy=\"0.03\" izz=\"0.001\"", "ixx=\"0\" iyy=\"0\" izz=\"0\""),
               "ixx=\"1e-6\" iyy=\"1e-6\" izz=\"3e-6\"", "ixx=\"1e-6\" iyy=\"-0.01\" izz=\"1e-6\"");
  EXPECT_THROW(load_urdf(test::write_file("compat_locked.urdf", replaced(bad_sensor, "MESH1", dir + "/meshes/l1.dae"))),
               ModelError);  // l1 + its sensor alone move with j1: not physical
  LoadOptions options;
  options.actuated_joints = {"j2"};
  options.locked_positions = {{"j1", 0.3}};
  const RobotModel model =
      load_urdf(test::write_file("compat_locked.urdf", replaced(bad_sensor, "MESH1", dir + "/meshes/l1.dae")), options);
  EXPECT_EQ(model.dof(), 1);
  bool noted = false;
  for (const auto& note : model.load_report().ignored) noted |= note.find("link 'l1_sensor' on the fixed base") == 0;
  EXPECT_TRUE(noted);
  // Zero mass with an inertia on a moving link: refused by strict, dropped by repair.
  const std::string moving = replaced(kArm, "<mass value=\"0.01\"/>", "<mass value=\"0\"/>");
  const std::string path = test::write_file("compat_zero_mass.urdf", replaced(moving, "MESH1", dir + "/meshes/l1.dae"));
  try {
    load_urdf(path);
    ADD_FAILURE();
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("link 'l1_sensor' <inertial>: inertia given for zero mass on a moving link"),
              std::string::npos)
        << e.what();
  }
  LoadOptions repair;
  repair.inertia = InertiaPolicy::kRepair;
  EXPECT_NEAR(load_urdf(path, repair).body(0).mass.mass_kg, 2.0, 1e-15);
}

constexpr const char* kMeshLink = R"(<?xml version="1.0"?>
<robot name="uri">
  <link name="base"><collision><geometry><mesh filename="URI" SCALE/></geometry></collision></link>
</robot>
)";

Extents base_extents(const std::string& uri, const std::string& scale = "", const LoadOptions& options = {}) {
  std::string xml = replaced(replaced(kMeshLink, "URI", uri), "SCALE", scale);
  const RobotModel model = load_urdf(test::write_file("compat_uri.urdf", xml), options);
  EXPECT_EQ(model.base_shapes().size(), 1u);
  return extents(model.base_shapes().at(0).vertices_m);
}

TEST(UrdfCompat, MeshUrisRelativeFilePercentEncodedAndPackages) {
  const std::string dir = compat_dir("uri");
  write_text(dir + "/my meshes/box.stl", ascii_stl(kRaw));
  write_text(test::temp_dir() + "/compat_rel/box.stl", ascii_stl(kRaw));
  const Extents raw = extents(kRaw);
  LoadOptions no_env;
  no_env.use_environment = false;
  expect_same_extents(base_extents("compat_rel/box.stl", "", no_env), raw, "relative path");
  expect_same_extents(base_extents("file://" + dir + "/my%20meshes/box.stl", "", no_env), raw, "file:// encoded");
  expect_same_extents(base_extents("file://localhost" + dir + "/my%20meshes/box.stl", "", no_env), raw, "localhost");
  expect_same_extents(base_extents("file://" + dir + "/my meshes/box.stl", "", no_env), raw, "file:// plain");
  expect_same_extents(base_extents("compat_rel/box.stl", "scale=\"0.5 2 1\"", no_env),
                      extents(box_corners({-0.005, -0.04, 0.0}, {0.015, 0.1, 0.5})), "scale");
  LoadOptions by_option = no_env;
  by_option.packages["pkg"] = dir;
  expect_same_extents(base_extents("package://pkg/my%20meshes/box.stl", "", by_option), raw, "package encoded");
  // An empty authority (package:///NAME/PATH, as some published files write).
  expect_same_extents(base_extents("package:///pkg/my%20meshes/box.stl", "", by_option), raw, "package:///");

  // ROS 1 and ROS 2 package search.
  write_text(dir + "/ros1/ros_pkg/box.stl", ascii_stl(kRaw));
  write_text(dir + "/ament/share/ament_pkg/box.stl", ascii_stl(kRaw));
  ::setenv("ROS_PACKAGE_PATH", (dir + "/nowhere:" + dir + "/ros1").c_str(), 1);
  ::setenv("AMENT_PREFIX_PATH", (dir + "/nowhere:" + dir + "/ament").c_str(), 1);
  expect_same_extents(base_extents("package://ros_pkg/box.stl"), raw, "ROS_PACKAGE_PATH");
  expect_same_extents(base_extents("package://ament_pkg/box.stl"), raw, "AMENT_PREFIX_PATH");
  ::unsetenv("ROS_PACKAGE_PATH");
  ::unsetenv("AMENT_PREFIX_PATH");

  auto expect_refused = [&](const std::string& uri, const std::string& text) {
    try {
      base_extents(uri, "", by_option);
      ADD_FAILURE() << uri;
    } catch (const ModelError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find("compat_uri.urdf"), std::string::npos) << message;
      EXPECT_NE(message.find("link 'base' <collision>"), std::string::npos) << message;
      EXPECT_NE(message.find("URI '" + uri + "'"), std::string::npos) << message;
      EXPECT_NE(message.find(text), std::string::npos) << message;
    }
  };
  expect_refused("package:///", "has no package name; expected package://NAME/PATH");
  expect_refused("package://", "has no package name; expected package://NAME/PATH");
  expect_refused("file://" + dir + "/my%2meshes/box.stl", "malformed percent escape");
  expect_refused("package://ros_pkg/box.stl", "package 'ros_pkg'");
}

// A parallel gripper whose second finger mimics the first: the follower is
// locked at offset + multiplier × the leader's locked position.
constexpr const char* kGripper = R"(<?xml version="1.0"?>
<robot name="gripper">
  <link name="palm"/>
  <joint name="finger_a_joint" type="prismatic"><parent link="palm"/><child link="finger_a"/>
    <axis xyz="1 0 0"/><limit lower="0" upper="0.04" velocity="0.1" effort="20"/></joint>
  <link name="finger_a"><inertial><mass value="0.1"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="finger_b_joint" type="prismatic"><parent link="palm"/><child link="finger_b"/>
    <axis xyz="1 0 0"/><limit lower="-0.04" upper="0" velocity="0.1" effort="20"/>
    <mimic joint="finger_a_joint" multiplier="-1" offset="0.005"/></joint>
  <link name="finger_b"><inertial><mass value="0.1"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial></link>
</robot>
)";

TEST(UrdfCompat, MimicJointsAreLockedToTheirLeader) {
  const std::string path = test::write_file("compat_gripper.urdf", kGripper);
  const RobotModel model = load_urdf(path);
  ASSERT_EQ(model.dof(), 1);
  EXPECT_EQ(model.joint_names()[0], "finger_a_joint");
  ASSERT_EQ(model.locked_joints().size(), 1u);
  EXPECT_EQ(model.locked_joints()[0].position, 0.005);
  ASSERT_EQ(model.load_report().ignored.size(), 1u);
  EXPECT_NE(model.load_report().ignored[0].find("joint 'finger_b_joint' mimics joint 'finger_a_joint'"),
            std::string::npos);
  // Leader locked at 0.03: the follower at 0.005 − 0.03, seen in its link's position.
  LoadOptions locked;
  locked.actuated_joints = {};
  locked.locked_positions = {{"finger_a_joint", 0.03}};
  locked.actuated_joints = {"finger_b_joint"};
  const RobotModel independent = load_urdf(path, locked);
  EXPECT_EQ(independent.dof(), 1);  // selected: moves independently, with a note
  EXPECT_NE(independent.load_report().ignored.at(0).find("moves independently"), std::string::npos);
  LoadOptions none;
  none.actuated_joints = {"finger_a_joint"};
  none.locked_positions = {{"finger_a_joint", 0.0}};
  EXPECT_THROW(load_urdf(path, none), ModelError);  // both actuated and locked
  // Without actuated joints the palm is all base: lock both through the leader.
  const std::string with_arm = replaced(kGripper, "<link name=\"palm\"/>",
                                        "<link name=\"root\"/><joint name=\"wrist\" type=\"revolute\"><parent "
                                        "link=\"root\"/><child link=\"palm\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" "
                                        "upper=\"1\" velocity=\"1\" effort=\"1\"/></joint><link name=\"palm\"><inertial><mass "
                                        "value=\"0.5\"/><inertia ixx=\"1e-3\" iyy=\"1e-3\" izz=\"1e-3\" ixy=\"0\" ixz=\"0\" "
                                        "iyz=\"0\"/></inertial></link>");
  LoadOptions wrist_only;
  wrist_only.actuated_joints = {"wrist"};
  wrist_only.locked_positions = {{"finger_a_joint", 0.03}};
  const RobotModel wrist = load_urdf(test::write_file("compat_wrist.urdf", with_arm), wrist_only);
  const auto& b = wrist.links()[static_cast<std::size_t>(wrist.link_index("finger_b"))];
  EXPECT_NEAR(b.in_body.translation_m.x(), 0.005 - 0.03, 1e-15);
  const auto& a = wrist.links()[static_cast<std::size_t>(wrist.link_index("finger_a"))];
  EXPECT_NEAR(a.in_body.translation_m.x(), 0.03, 1e-15);
}

// The check flags a joint that lies far from its parent's shapes: here link
// meshes exported turned −90° about x (y where z should be).
TEST(UrdfCompat, CheckFlagsJointsFarFromTheirParentShapes) {
  const std::string dir = compat_dir("far");
  // l1 should reach from z = 0 to 0.5 and l2 from 0 to 0.4; both lie along −y.
  write_text(dir + "/meshes/l1.dae", collada(box_corners({-0.03, -0.5, -0.03}, {0.03, 0.0, 0.03}), "Z_UP", 1.0));
  write_text(dir + "/meshes/l2.dae", collada(box_corners({-0.03, -0.4, -0.03}, {0.03, 0.0, 0.03}), "Z_UP", 1.0));
  const std::string xml = replaced(replaced(kArm, "MESH1", dir + "/meshes/l1.dae"),
                                   "<origin xyz=\"0 0 0.2\"/><geometry><cylinder radius=\"0.03\" length=\"0.4\"/>",
                                   "<geometry><mesh filename=\"" + dir + "/meshes/l2.dae\"/>");
  LoadOptions options;
  options.check = true;
  const RobotModel model = load_urdf(test::write_file("compat_far.urdf", xml), options);
  std::ostringstream out;
  // l1's sensor joint lies 0.47 m off l1's turned box and l2's antenna joint
  // 0.17 m off l2's (the sensors have no shapes); j2 passes, being on l2's
  // box, whose corner is its origin whatever the axis.
  EXPECT_EQ(print_load_check(out, model), 2) << out.str();
  EXPECT_NE(out.str().find("FAR joint 'l1_sensor_joint': 470.0 mm from link 'l1', link 'l1_sensor' has no shapes"),
            std::string::npos)
      << out.str();
  EXPECT_NE(out.str().find("FAR joint 'l2_antenna_joint': 170.0 mm from link 'l2'"), std::string::npos) << out.str();
  // On the parent side j2 is off too: 3 of the 4 joints.
  EXPECT_NE(out.str().find("parent side alone: 3 of 4 joints beyond 50.0 mm"), std::string::npos) << out.str();
}

}  // namespace
}  // namespace safeprio::engine
