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
#include <iterator>
#include <random>

#include "engine/model/icub_support.hpp"

namespace safeprio::engine {
namespace {

constexpr double kDeg = M_PI / 180.0;

std::string icub_urdf() {
  return std::string(SAFEPRIO_SOURCE_DIR) + "/assets/robots/icub_upper_body/icub_upper_body.urdf";
}

std::vector<std::string> joints() { return test::upper_body_joints(); }

RobotModel ours(bool collision = true) { return test::load_with_joints(icub_urdf(), joints(), collision); }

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

using test::random_in_limits;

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
  std::mt19937 rng(3);
  test::expect_gravity_compensation_holds(model, posture());
  test::expect_gravity_compensation_holds(model, random_in_limits(model, rng));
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
  const test::ModelAgreement a =
      test::compare_models(full, model, std::vector<std::string>(std::begin(kFrames), std::end(kFrames)), 20);
  std::printf("icub_upper_body vs iCub v2.5 over 20 configurations: worst position %.3g m, "
              "worst |dM| %.3g kg m^2 (max |M| %.3g), worst |df| %.3g N m (max |f| %.3g)\n",
              a.worst_position_m, a.worst_m, a.max_m, a.worst_f, a.max_f);
  RecordProperty("worst_position_m", std::to_string(a.worst_position_m));
  RecordProperty("worst_mass_matrix", std::to_string(a.worst_m));
  RecordProperty("worst_bias", std::to_string(a.worst_f));
  // Measured (README.md of the asset): the composite bodies reproduce the
  // full description's dynamics up to the 12-digit rounding of the table.
  EXPECT_LT(a.worst_position_m, 1e-3);
  EXPECT_LT(a.worst_m, 1e-9 * a.max_m);
  EXPECT_LT(a.worst_f, 1e-9 * a.max_f);
}

}  // namespace
}  // namespace safeprio::engine
