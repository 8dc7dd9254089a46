// The project's whole-body iCub (assets/robots/icub): the upper body's 17
// joints plus six per leg (29 DOF), the legs' limits of the iCub v2.5
// description, gravity compensation under Bullet's own dynamics, and agreement
// with the full iCub v2.5 description (../shared/real-models/icub) when it is
// present.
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

std::string icub_urdf() { return std::string(SAFEPRIO_SOURCE_DIR) + "/assets/robots/icub/icub.urdf"; }

const char* const kLegJoints[] = {"hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle_pitch", "ankle_roll"};

std::vector<std::string> joints() {
  std::vector<std::string> out = test::upper_body_joints();
  for (const char* side : {"r_", "l_"})
    for (const char* j : kLegJoints) out.push_back(std::string(side) + j);
  return out;
}

RobotModel ours(bool collision = true) { return test::load_with_joints(icub_urdf(), joints(), collision); }

TEST(IcubWholeBody, TwentyNineJointsWithTheDescriptionsLegLimits) {
  const RobotModel all = load_urdf(icub_urdf());  // no selection: every joint of the file
  EXPECT_EQ(all.dof(), 29);
  const RobotModel model = ours();
  ASSERT_EQ(model.joint_names(), joints());
  // iCub v2.5's leg limits: position (deg), torque (N m), velocity (rad/s).
  const double lower_deg[] = {-45, -20, -80, -124, -35, -25};
  const double upper_deg[] = {134, 120, 80, 4, 35, 25};
  const double effort[] = {55.5, 37, 37, 37, 37, 37};
  const double velocity[] = {5.1, 7.64, 7.64, 7.64, 7.64, 7.64};
  for (int i = 17; i < 29; ++i) {
    const int k = (i - 17) % 6;
    const auto& l = model.body(i).limits;
    EXPECT_NEAR(l.lower, lower_deg[k] * M_PI / 180.0, 0.005) << model.joint_names()[i];
    EXPECT_NEAR(l.upper, upper_deg[k] * M_PI / 180.0, 0.005) << model.joint_names()[i];
    EXPECT_EQ(l.effort, effort[k]) << model.joint_names()[i];
    EXPECT_EQ(l.velocity, velocity[k]) << model.joint_names()[i];
    EXPECT_FALSE(model.body(i).shapes.empty()) << model.joint_names()[i] << " has collision geometry";
  }
  // The sole plates: with every joint at 0 both contact frames lie in one
  // horizontal plane 0.63 m below the waist, mirror images about the sagittal
  // plane up to the description's own left/right differences (< 0.2 mm).
  DynamicsWorkspace ws(model);
  forward_kinematics(model, ws, Eigen::VectorXd::Zero(29), Eigen::VectorXd::Zero(29));
  const Eigen::Vector3d r = point_position(ws, model.point("r_sole_contact"));
  const Eigen::Vector3d l = point_position(ws, model.point("l_sole_contact"));
  EXPECT_NEAR(r.z(), -(0.119913 + 0.0887 + 0.145825 + 0.2005 + 0.075), 1e-9);
  EXPECT_NEAR(l.z(), r.z(), 1e-9);
  EXPECT_NEAR(l.y(), -r.y(), 2e-4);
  EXPECT_NEAR(l.x(), r.x(), 2e-4);
  // The iCub v2.5 is a 33 kg robot (waist, legs, torso, arms, head).
  EXPECT_NEAR(model.total_mass_kg(), 33.06, 0.01);
}

TEST(IcubWholeBody, GravityCompensationHoldsItStillInBullet) {
  const RobotModel model = ours(false);
  std::mt19937 rng(5);
  test::expect_gravity_compensation_holds(model, Eigen::VectorXd::Zero(29));
  test::expect_gravity_compensation_holds(model, test::random_in_limits(model, rng));
}

const char* const kFrames[] = {"r_hand_dh_frame", "l_hand_dh_frame", "head", "r_upper_leg", "r_lower_leg",
                               "r_ankle_1", "r_sole", "l_upper_leg", "l_lower_leg", "l_ankle_1", "l_sole"};

TEST(IcubWholeBody, AgreesWithTheFullIcubDescription) {
  const std::string real = test::icub_dir() + "/model.urdf";
  if (!std::filesystem::exists(real))
    GTEST_SKIP() << "no iCub model at " << test::icub_dir() << " (../shared/real-models/icub is absent)";
  LoadOptions options;
  options.actuated_joints = joints();  // the neck is locked at 0, as it is rigid in ours
  options.packages["iCub"] = test::icub_dir();
  options.use_environment = false;
  options.load_collision = false;
  const RobotModel full = load_urdf(real, options);
  const RobotModel model = ours(false);
  ASSERT_EQ(full.joint_names(), model.joint_names());
  EXPECT_NEAR(full.total_mass_kg(), model.total_mass_kg(), 1e-9);
  const test::ModelAgreement a =
      test::compare_models(full, model, std::vector<std::string>(std::begin(kFrames), std::end(kFrames)), 29);
  std::printf("icub vs iCub v2.5 over 20 configurations: worst position %.3g m, worst |dM| %.3g kg m^2 "
              "(max |M| %.3g), worst |df| %.3g N m (max |f| %.3g)\n",
              a.worst_position_m, a.worst_m, a.max_m, a.worst_f, a.max_f);
  EXPECT_LT(a.worst_position_m, 1e-9);
  EXPECT_LT(a.worst_m, 1e-9 * a.max_m);
  EXPECT_LT(a.worst_f, 1e-9 * a.max_f);
}

}  // namespace
}  // namespace safeprio::engine
