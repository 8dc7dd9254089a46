// The project's iCub upper body (assets/robots/icub_upper_body): 17 DOF, the
// paper's limits, gravity compensation, and agreement with the full iCub v2.5
// description (../shared/real-models/icub) when it is present.
#include "safeprio/engine/model/rigid_body_dynamics.hpp"
#include "safeprio/engine/model/urdf_loader.hpp"
#include "safeprio/engine/sim/sim_world.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "engine/engine_test_support.hpp"

namespace safeprio::engine {
namespace {

constexpr double kDeg = M_PI / 180.0;

std::string icub_urdf() {
  return std::string(SAFEPRIO_SOURCE_DIR) + "/assets/robots/icub_upper_body/icub_upper_body.urdf";
}

std::vector<std::string> joints() {
  std::vector<std::string> out{"torso_pitch", "torso_roll", "torso_yaw"};
  for (const char* side : {"r_", "l_"})
    for (const char* j :
         {"shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_prosup", "wrist_pitch", "wrist_yaw"})
      out.push_back(std::string(side) + j);
  return out;
}

RobotModel ours(bool collision = true) {
  LoadOptions options;
  options.actuated_joints = joints();
  options.load_collision = collision;
  return load_urdf(icub_urdf(), options);
}

// The paper's q*: torso 0, right arm [0 30 0 45 0 0 0], left [-20 30 0 45 0 0 0] deg.
Eigen::VectorXd posture() {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(17);
  q[4] = 30 * kDeg;
  q[6] = 45 * kDeg;
  q[10] = -20 * kDeg;
  q[11] = 30 * kDeg;
  q[13] = 45 * kDeg;
  return q;
}

Eigen::VectorXd random_in_limits(const RobotModel& model, std::mt19937& rng) {
  Eigen::VectorXd q(model.dof());
  for (int i = 0; i < model.dof(); ++i) {
    const auto& l = model.body(i).limits;
    q[i] = std::uniform_real_distribution<double>(l.lower, l.upper)(rng);
  }
  return q;
}

TEST(IcubUpperBody, SeventeenJointsWithThePapersLimitsAndTheAssumedTorques) {
  const RobotModel all = load_urdf(icub_urdf());  // no selection: every joint of the file
  EXPECT_EQ(all.dof(), 17);
  const RobotModel model = ours();
  ASSERT_EQ(model.joint_names(), joints());
  // docs/PAPER.md §6.1 (deg) and the authors' torque limits (N m).
  const double lower[] = {-20, -30, -50, -95.5, 0, -37, 15, -60, -80, -20};
  const double upper[] = {70, 30, 50, 10, 160.8, 80, 106, 60, 25, 25};
  const double effort[] = {36, 80, 80, 84, 84, 34, 20, 0.45, 0.65, 0.65};
  for (int i = 0; i < 17; ++i) {
    const int k = i < 3 ? i : 3 + (i - 3) % 7;
    EXPECT_NEAR(model.body(i).limits.lower, lower[k] * kDeg, 1e-12) << model.joint_names()[i];
    EXPECT_NEAR(model.body(i).limits.upper, upper[k] * kDeg, 1e-12) << model.joint_names()[i];
    EXPECT_EQ(model.body(i).limits.effort, effort[k]) << model.joint_names()[i];
  }
  const Eigen::VectorXd q = posture();
  for (int i = 0; i < 17; ++i) {
    EXPECT_GE(q[i], model.body(i).limits.lower);
    EXPECT_LE(q[i], model.body(i).limits.upper);
  }
  // Every moving link has its own primitives (docs/GEOMETRY.md: a body
  // without shapes could not be checked against the obstacles).
  for (const auto& body : model.bodies()) EXPECT_FALSE(body.shapes.empty()) << body.link_name;
  EXPECT_FALSE(model.base_shapes().empty());
  // The iCub v2.5 upper body with the head, plus the waist.
  std::printf("icub_upper_body: total mass with the fixed base %.3f kg\n", model.total_mass_kg());
}

TEST(IcubUpperBody, GravityCompensationHoldsItStill) {
  const RobotModel model = ours(false);
  SimWorld world(model);
  auto view = world.make_view();
  std::mt19937 rng(3);
  for (const Eigen::VectorXd& q0 : {posture(), random_in_limits(model, rng)}) {
    world.reset(q0, Eigen::VectorXd::Zero(17));
    for (int k = 0; k < 1000; ++k) {
      world.update_view(view);
      world.step(view.bias);
    }
    EXPECT_LT((world.q() - q0).cwiseAbs().maxCoeff(), 1e-6);
    EXPECT_LT(world.qd().cwiseAbs().maxCoeff(), 1e-6);
    // Without compensation it falls by far more.
    world.reset(q0, Eigen::VectorXd::Zero(17));
    for (int k = 0; k < 1000; ++k) world.step(Eigen::VectorXd::Zero(17));
    EXPECT_GT((world.q() - q0).cwiseAbs().maxCoeff(), 0.1);
  }
}

// The frames whose positions must agree (the hand, elbow, wrist and
// shoulder, both sides, plus the head and the upper-arm frames).
const char* const kFrames[] = {"r_shoulder_1", "r_elbow_1", "r_wrist_1", "r_hand_dh_frame", "r_upper_arm",
                               "l_shoulder_1", "l_elbow_1", "l_wrist_1", "l_hand_dh_frame", "l_upper_arm",
                               "head", "chest"};

TEST(IcubUpperBody, AgreesWithTheFullIcubDescription) {
  const std::string real = test::icub_dir() + "/model.urdf";
  if (!std::filesystem::exists(real))
    GTEST_SKIP() << "no iCub model at " << test::icub_dir() << " (../shared/real-models/icub is absent)";
  LoadOptions options;
  options.actuated_joints = joints();
  options.packages["iCub"] = test::icub_dir();
  options.use_environment = false;
  options.load_collision = false;
  const RobotModel full = load_urdf(real, options);
  const RobotModel model = ours(false);
  ASSERT_EQ(full.joint_names(), model.joint_names());
  DynamicsWorkspace ws_full(full), ws_ours(model);
  const Eigen::Vector3d g(0, 0, -9.81);
  Eigen::MatrixXd m_full(17, 17), m_ours(17, 17);
  Eigen::VectorXd f_full(17), f_ours(17);
  std::mt19937 rng(20);
  double worst_position = 0.0, worst_m = 0.0, worst_f = 0.0, max_m = 0.0, max_f = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = random_in_limits(model, rng);
    const Eigen::VectorXd qd = test::random_vector(rng, 17, 1.0);
    forward_kinematics(full, ws_full, q, qd);
    forward_kinematics(model, ws_ours, q, qd);
    for (const char* frame : kFrames) {
      const double d = (point_position(ws_full, full.point(frame)) - point_position(ws_ours, model.point(frame))).norm();
      worst_position = std::max(worst_position, d);
      EXPECT_LT(d, 1e-3) << frame << " at trial " << trial;
    }
    mass_matrix(full, ws_full, m_full);
    mass_matrix(model, ws_ours, m_ours);
    bias_forces(full, ws_full, g, f_full);
    bias_forces(model, ws_ours, g, f_ours);
    worst_m = std::max(worst_m, (m_full - m_ours).cwiseAbs().maxCoeff());
    worst_f = std::max(worst_f, (f_full - f_ours).cwiseAbs().maxCoeff());
    max_m = std::max(max_m, m_full.cwiseAbs().maxCoeff());
    max_f = std::max(max_f, f_full.cwiseAbs().maxCoeff());
  }
  std::printf("icub_upper_body vs iCub v2.5 over 20 configurations: worst position %.3g m, "
              "worst |dM| %.3g kg m^2 (max |M| %.3g), worst |df| %.3g N m (max |f| %.3g)\n",
              worst_position, worst_m, max_m, worst_f, max_f);
  RecordProperty("worst_position_m", std::to_string(worst_position));
  RecordProperty("worst_mass_matrix", std::to_string(worst_m));
  RecordProperty("worst_bias", std::to_string(worst_f));
  // Measured (README.md of the asset): the composite bodies reproduce the
  // full description's dynamics up to the 12-digit rounding of the table.
  EXPECT_LT(worst_m, 1e-9 * max_m);
  EXPECT_LT(worst_f, 1e-9 * max_f);
}

}  // namespace
}  // namespace safeprio::engine
