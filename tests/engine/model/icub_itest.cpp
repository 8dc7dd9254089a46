// The real iCub description (../shared/real-models/icub): CAD meshes in mm,
// package:// URIs, rotated inertial frames, oblique axes, 174 massless links.
#include "safeprio/engine/sim/sim_world.hpp"
#include "safeprio/engine/model/urdf_loader.hpp"

#include <gtest/gtest.h>

#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <filesystem>

#include "engine/engine_test_support.hpp"

namespace safeprio::engine {
namespace {

std::vector<std::string> upper_body_joints() {
  std::vector<std::string> joints{"torso_pitch", "torso_roll", "torso_yaw"};
  for (const char* side : {"r_", "l_"}) {
    for (const char* j : {"shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_prosup", "wrist_pitch",
                          "wrist_yaw"}) {
      joints.push_back(std::string(side) + j);
    }
  }
  return joints;
}

class Icub : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(test::icub_dir() + "/model.urdf")) {
      GTEST_SKIP() << "no iCub model at " << test::icub_dir() << " (../shared/real-models/icub is absent)";
    }
  }
  static RobotModel load() {
    LoadOptions options;
    options.actuated_joints = upper_body_joints();
    options.packages["iCub"] = test::icub_dir();
    options.use_environment = false;
    return load_urdf(test::icub_dir() + "/model.urdf", options);
  }
};

TEST_F(Icub, UpperBodyLoadsWithMeshesAndTheFilesLimits) {
  const RobotModel model = load();
  ASSERT_EQ(model.dof(), 17);
  EXPECT_EQ(model.joint_names(), upper_body_joints());
  EXPECT_EQ(model.links().size(), 213u);
  EXPECT_EQ(model.locked_joints().size(), 32u - 17u);
  // Limits straight from the file, read independently with urdfdom.
  const auto urdf = urdf::parseURDFFile(test::icub_dir() + "/model.urdf");
  ASSERT_TRUE(urdf);
  for (int i = 0; i < model.dof(); ++i) {
    const auto joint = urdf->getJoint(model.body(i).joint_name);
    EXPECT_EQ(model.body(i).limits.lower, joint->limits->lower) << joint->name;
    EXPECT_EQ(model.body(i).limits.upper, joint->limits->upper) << joint->name;
  }
  // docs/PAPER.md §6.1: shoulder_roll 0 / 160.8 deg, elbow 15 / 106 deg.
  EXPECT_NEAR(model.body(model.joint_index("r_shoulder_roll")).limits.upper * 180 / M_PI, 160.8, 0.05);
  EXPECT_NEAR(model.body(model.joint_index("l_elbow")).limits.lower * 180 / M_PI, 15.0, 0.05);

  std::size_t shapes = 0, hull_vertices = 0, mesh_vertices = 0, max_hull = 0;
  double worst_error = 0.0;
  auto count = [&](const std::vector<CollisionShape>& list) {
    for (const auto& s : list) {
      ++shapes;
      hull_vertices += s.vertices_m.size();
      mesh_vertices += s.mesh_vertices;
      max_hull = std::max(max_hull, s.vertices_m.size());
      worst_error = std::max(worst_error, s.hull_error_m);
      EXPECT_LE(s.hull_error_m, 2e-3) << s.source;
      EXPECT_EQ(s.type, ShapeType::kConvexHull);
    }
  };
  count(model.base_shapes());
  for (const auto& body : model.bodies()) count(body.shapes);
  std::printf("iCub upper body: load %.3f s, %zu collision meshes (%zu mesh vertices) -> %zu hull vertices "
              "(max %zu per hull), worst hull error %.3f mm, total mass %.3f kg\n",
              model.load_time_s(), shapes, mesh_vertices, hull_vertices, max_hull, 1e3 * worst_error,
              model.total_mass_kg());
  EXPECT_GT(shapes, 20u);
  EXPECT_GT(mesh_vertices, 10000u);  // the CAD meshes were really read
}

TEST_F(Icub, GravityCompensationHoldsTheUpperBodyStill) {
  const RobotModel model = load();
  SimWorld world(model);
  auto view = world.make_view();
  const double deg = M_PI / 180.0;
  // A feasible pose: arms forward and bent (inside every joint's limits).
  Eigen::VectorXd q = Eigen::VectorXd::Zero(17);
  for (int side = 0; side < 2; ++side) {
    const int o = 3 + 7 * side;
    q[o + 0] = -30 * deg;  // shoulder pitch
    q[o + 1] = 30 * deg;   // shoulder roll
    q[o + 3] = 50 * deg;   // elbow
  }
  world.reset(q, Eigen::VectorXd::Zero(17));
  for (int k = 0; k < 1000; ++k) {
    world.update_view(view);
    world.step(view.bias);
  }
  EXPECT_LT((world.q() - q).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT(world.qd().cwiseAbs().maxCoeff(), 1e-6);
}

}  // namespace
}  // namespace safeprio::engine
