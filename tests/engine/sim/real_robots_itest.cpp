// Real robot descriptions against Bullet: at a random state, the mass matrix
// and bias forces of the engine's CRBA/RNEA must equal the ones Bullet's
// articulated-body algorithm implies. Bullet's M⁻¹ and f come from its
// accelerations: q̈(τ) = M⁻¹(τ − f), one step per unit torque.
//
// Runs on the real iCub when ../shared/real-models is present, and on every
// file listed in SAFEPRIO_ROBOT_FILES (';'-separated entries
// `URDF[|NAME=DIR,...][|JOINT,...]`: packages, then actuated joints), which is
// how docs/ROBOTS.md's compatibility table is measured; prints one table row
// per robot.
#include "safeprio/engine/sim/sim_world.hpp"

#include <gtest/gtest.h>

#include <Eigen/LU>

#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "engine/engine_test_support.hpp"
#include "safeprio/engine/model/rigid_body_dynamics.hpp"

namespace safeprio::engine {
namespace {

struct Comparison {
  double mass_error = 0.0;  // max |M_bullet − M| / max |M|
  double bias_error = 0.0;  // max |f_bullet − f| / max(max |f|, 1e-9)
  double qdd_error = 0.0;   // Bullet's q̈ against M⁻¹(τ − f), relative to max |q̈|
};

Comparison compare_with_bullet(const RobotModel& model, std::uint32_t seed) {
  const int n = model.dof();
  std::mt19937 rng(seed);
  Eigen::VectorXd q = test::random_vector(rng, n, 1.0);
  const Eigen::VectorXd qd = test::random_vector(rng, n, 0.5);
  for (int i = 0; i < n; ++i) {  // inside the limits (prismatic joints have small ranges)
    const auto& l = model.body(i).limits;
    if (std::isfinite(l.lower) && std::isfinite(l.upper)) q[i] = 0.5 * (l.lower + l.upper) + 0.5 * (l.upper - l.lower) * q[i];
  }
  DynamicsWorkspace ws(model);
  forward_kinematics(model, ws, q, qd);
  Eigen::MatrixXd mass(n, n);
  mass_matrix(model, ws, mass);
  Eigen::VectorXd bias(n);
  const Eigen::Vector3d gravity(0, 0, -9.81);
  bias_forces(model, ws, gravity, bias);

  SimWorld world(model);
  const double dt = world.options().dt_s;
  auto acceleration = [&](const Eigen::VectorXd& tau) {
    world.set_state(q, qd);
    world.step(tau);
    return Eigen::VectorXd((world.qd() - qd) / dt);
  };
  const Eigen::VectorXd a0 = acceleration(Eigen::VectorXd::Zero(n));
  const double unit = std::max(1.0, bias.cwiseAbs().maxCoeff());
  Eigen::MatrixXd inverse(n, n);
  Comparison out;
  const Eigen::MatrixXd engine_inverse = mass.inverse();
  double qdd_scale = a0.cwiseAbs().maxCoeff();
  for (int j = 0; j < n; ++j) {
    const Eigen::VectorXd tau = unit * Eigen::VectorXd::Unit(n, j);
    const Eigen::VectorXd a = acceleration(tau);
    inverse.col(j) = (a - a0) / unit;
    const Eigen::VectorXd predicted = engine_inverse * (tau - bias);
    qdd_scale = std::max(qdd_scale, predicted.cwiseAbs().maxCoeff());
    out.qdd_error = std::max(out.qdd_error, (a - predicted).cwiseAbs().maxCoeff());
  }
  out.qdd_error = std::max(out.qdd_error, (a0 + engine_inverse * bias).cwiseAbs().maxCoeff()) / qdd_scale;
  const Eigen::MatrixXd bullet_mass = inverse.inverse();
  const Eigen::VectorXd bullet_bias = -bullet_mass * a0;
  out.mass_error = (bullet_mass - mass).cwiseAbs().maxCoeff() / mass.cwiseAbs().maxCoeff();
  out.bias_error = (bullet_bias - bias).cwiseAbs().maxCoeff() / std::max(bias.cwiseAbs().maxCoeff(), 1e-9);
  return out;
}

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> out;
  std::stringstream stream(text);
  for (std::string item; std::getline(stream, item, separator);) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

void check_robot(const std::string& urdf, const LoadOptions& options) {
  SCOPED_TRACE(urdf);
  const RobotModel model = load_urdf(urdf, options);
  ASSERT_GT(model.dof(), 0);
  const Comparison c = compare_with_bullet(model, 12);
  std::cout << "| " << model.name() << " | " << model.dof() << " | " << std::fixed << std::setprecision(3)
            << model.total_mass_kg() << " | " << model.load_time_s() << " | " << std::scientific << std::setprecision(1)
            << c.mass_error << " | " << c.bias_error << " | " << c.qdd_error << " | " << model.load_report().repaired.size()
            << " repaired, " << model.load_report().ignored.size() << " ignored |" << std::defaultfloat << std::endl;
  // Bullet's M⁻¹ is read off finite steps: 1e-6 relative leaves room for the
  // inversion of an ill-conditioned M (tiny finger links next to a torso).
  EXPECT_LT(c.qdd_error, 1e-6);
  EXPECT_LT(c.mass_error, 1e-6);
  EXPECT_LT(c.bias_error, 1e-6);
}

TEST(RealRobots, IcubMatchesBullet) {
  const std::string dir = test::icub_dir();
  if (!std::filesystem::exists(dir + "/model.urdf")) GTEST_SKIP() << "no real iCub at " << dir;
  LoadOptions options;
  options.packages["iCub"] = dir;
  options.load_collision = false;
  check_robot(dir + "/model.urdf", options);
}

TEST(RealRobots, FilesFromTheEnvironment) {
  const char* files = std::getenv("SAFEPRIO_ROBOT_FILES");
  if (files == nullptr) GTEST_SKIP() << "SAFEPRIO_ROBOT_FILES not set";
  for (const auto& entry : split(files, ';')) {
    const auto parts = split(entry, '|');
    LoadOptions options;
    if (const char* policy = std::getenv("SAFEPRIO_ROBOT_INERTIA")) options.inertia = parse_inertia_policy(policy);
    if (parts.size() > 1) {
      for (const auto& package : split(parts[1], ',')) options.packages.insert(parse_package_option(package));
    }
    if (parts.size() > 2) options.actuated_joints = split(parts[2], ',');
    try {
      check_robot(parts.at(0), options);
    } catch (const std::exception& e) {
      ADD_FAILURE() << parts.at(0) << ": " << e.what();
      std::cout << "| " << parts.at(0) << " | refused: " << e.what() << " |" << std::endl;
    }
  }
}

}  // namespace
}  // namespace safeprio::engine
