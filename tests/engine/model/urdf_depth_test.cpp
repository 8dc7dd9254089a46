// A URDF chain far deeper than any robot loads without recursion (it once
// overflowed the stack), with bodies numbered depth first and in file order.
#include "safeprio/engine/model/urdf_loader.hpp"

#include <gtest/gtest.h>

#include <string>

namespace safeprio::engine {
namespace {

// `links` links in one chain; every `every`-th joint is revolute, the others
// fixed. Each link has a 1 kg mass 0.1 m along x.
std::string chain_urdf(int links, int every) {
  std::string xml = "<robot name='chain'>\n";
  for (int i = 0; i < links; ++i) {
    xml += "<link name='l" + std::to_string(i) +
           "'><inertial><mass value='1'/><origin xyz='0.1 0 0'/>"
           "<inertia ixx='1e-3' iyy='1e-3' izz='1e-3' ixy='0' ixz='0' iyz='0'/></inertial></link>\n";
  }
  for (int i = 1; i < links; ++i) {
    const bool fixed = i % every != 1 % every;
    xml += "<joint name='j" + std::to_string(i) + "' type='" + (fixed ? "fixed" : "revolute") + "'><parent link='l" +
           std::to_string(i - 1) + "'/><child link='l" + std::to_string(i) + "'/><origin xyz='0.2 0 0'/>" +
           (fixed ? "" : "<axis xyz='0 0 1'/><limit lower='-1' upper='1' effort='10' velocity='1'/>") + "</joint>\n";
  }
  return xml + "</robot>\n";
}

TEST(UrdfDepth, TenThousandLinkChainLoadsIteratively) {
  LoadOptions options;
  options.load_collision = false;
  const RobotModel model = load_urdf_string(chain_urdf(10000, 100), "chain.urdf", ".", options);
  ASSERT_EQ(model.dof(), 100);  // joints j1, j101, ..., j9901
  for (int k = 0; k < model.dof(); ++k) {
    const Body& b = model.body(k);
    EXPECT_EQ(b.joint_name.front(), 'j');  // (not "j" + number: GCC 12's false -Wrestrict)
    EXPECT_EQ(b.joint_name.substr(1), std::to_string(100 * k + 1));
    EXPECT_EQ(b.parent, k - 1);
    // The 99 fixed joints before this one move its origin by 99 · 0.2 m more.
    EXPECT_NEAR(b.origin_in_parent_m.x(), k == 0 ? 0.2 : 100 * 0.2, 1e-9);
  }
}

TEST(UrdfDepth, TooManyActuatedJointsAreRefusedWithTheCount) {
  LoadOptions options;
  options.load_collision = false;
  try {
    load_urdf_string(chain_urdf(3000, 2), "long.urdf", ".", options);
    FAIL() << "expected a ModelError";
  } catch (const ModelError& e) {
    EXPECT_EQ(std::string(e.what()), "long.urdf: 1500 actuated joints; at most 1000 are supported");
  }
}

TEST(UrdfDepth, SiblingsKeepFileOrderAndDepthFirstNumbering) {
  const std::string kMass =
      "<inertial><mass value='1'/><origin xyz='0.1 0 0'/>"
      "<inertia ixx='1e-3' iyy='1e-3' izz='1e-3' ixy='0' ixz='0' iyz='0'/></inertial>";
  // root → a (→ a1), root → b: depth first gives a, a1, b.
  const std::string xml =
      "<robot name='tree'><link name='root'/><link name='a'>" + kMass + "</link><link name='a1'>" + kMass +
      "</link><link name='b'>" + kMass + "</link>"
      "<joint name='ja' type='revolute'><parent link='root'/><child link='a'/><axis xyz='0 0 1'/>"
      "<limit lower='-1' upper='1' effort='1' velocity='1'/></joint>"
      "<joint name='jb' type='revolute'><parent link='root'/><child link='b'/><axis xyz='0 0 1'/>"
      "<limit lower='-1' upper='1' effort='1' velocity='1'/></joint>"
      "<joint name='ja1' type='revolute'><parent link='a'/><child link='a1'/><axis xyz='0 0 1'/>"
      "<limit lower='-1' upper='1' effort='1' velocity='1'/></joint></robot>";
  LoadOptions options;
  options.load_collision = false;
  const RobotModel model = load_urdf_string(xml, "tree.urdf", ".", options);
  ASSERT_EQ(model.dof(), 3);
  std::vector<std::string> names;
  for (int k = 0; k < 3; ++k) names.push_back(model.body(k).joint_name);
  // urdfdom keeps a link's child joints in file order: ja before jb.
  EXPECT_EQ(names, (std::vector<std::string>{"ja", "ja1", "jb"}));
  EXPECT_EQ(model.body(1).parent, 0);
  EXPECT_EQ(model.body(2).parent, -1);
}

}  // namespace
}  // namespace safeprio::engine
