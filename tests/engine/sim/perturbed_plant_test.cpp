// A SimWorld whose Bullet plant differs from the controller's model: Bullet
// follows the plant's dynamics (checked against the recursive algorithms on
// the plant), the view shows the model's, and an unperturbed copy of the
// model as plant reproduces the plain world bit for bit.
#include "safeprio/engine/sim/sim_world.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include <cmath>
#include <random>

#include "engine/engine_test_support.hpp"

namespace safeprio::engine {
namespace {

// Heavier links with the centres of mass moved: a plant the model does not know.
RobotModel heavier(const RobotModel& model) {
  RobotModel plant = model;
  for (int i = 0; i < plant.dof(); ++i) {
    MassProperties m = plant.body(i).mass;
    m.mass_kg *= 1.0 + 0.05 * (i + 1);
    m.inertia_kgm2 *= 1.0 + 0.05 * (i + 1);
    m.com_m += Eigen::Vector3d(0.01, -0.005, 0.002);
    plant.set_body_mass(i, m);
  }
  return plant;
}

// q̈ of `model` for τ at (q, q̇): M⁻¹(τ − f) by the recursive algorithms.
Eigen::VectorXd acceleration(const RobotModel& model, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                             const Eigen::VectorXd& tau) {
  DynamicsWorkspace ws(model);
  forward_kinematics(model, ws, q, qd);
  Eigen::MatrixXd mass(model.dof(), model.dof());
  Eigen::VectorXd bias(model.dof());
  mass_matrix(model, ws, mass);
  bias_forces(model, ws, Eigen::Vector3d(0, 0, -9.81), bias);
  return mass.ldlt().solve(tau - bias);
}

TEST(PerturbedPlant, BulletFollowsThePlantWhileTheViewShowsTheModel) {
  const RobotModel model = load_urdf(test::lwr_urdf());
  const RobotModel plant = heavier(model);
  std::mt19937 rng(3);
  const Eigen::VectorXd q = test::random_vector(rng, model.dof(), 1.0);
  const Eigen::VectorXd qd = test::random_vector(rng, model.dof(), 0.5);
  const Eigen::VectorXd tau = test::random_vector(rng, model.dof(), 5.0);

  SimWorld world(model, plant);
  world.reset(q, qd);
  auto view = world.make_view();
  world.update_view(view);
  DynamicsWorkspace ws(model);
  forward_kinematics(model, ws, q, qd);
  Eigen::MatrixXd nominal_mass(model.dof(), model.dof());
  mass_matrix(model, ws, nominal_mass);
  EXPECT_EQ(view.mass_matrix, nominal_mass);  // the controller's model, exactly

  world.step(tau);
  // Semi-implicit Euler: q̇₁ = q̇₀ + dt q̈ with the plant's q̈.
  const Eigen::VectorXd qdd_bullet = (world.qd() - qd) / world.options().dt_s;
  const Eigen::VectorXd qdd_plant = acceleration(plant, q, qd, tau);
  const Eigen::VectorXd qdd_model = acceleration(model, q, qd, tau);
  EXPECT_LT((qdd_bullet - qdd_plant).cwiseAbs().maxCoeff(), 1e-6 * (1.0 + qdd_plant.cwiseAbs().maxCoeff()));
  // ... and the model error is visible: the model predicts something else.
  EXPECT_GT((qdd_bullet - qdd_model).cwiseAbs().maxCoeff(), 1e-2);
}

TEST(PerturbedPlant, JointDampingAndFrictionActAsPlantTorques) {
  const RobotModel model = load_urdf(test::lwr_urdf());
  std::mt19937 rng(5);
  const Eigen::VectorXd q = test::random_vector(rng, model.dof(), 1.0);
  const Eigen::VectorXd qd = test::random_vector(rng, model.dof(), 0.5);
  const Eigen::VectorXd tau = test::random_vector(rng, model.dof(), 5.0);
  WorldOptions options;
  options.joint_damping_Nms = Eigen::VectorXd::LinSpaced(model.dof(), 0.1, 0.7);
  options.joint_friction_Nm = Eigen::VectorXd::LinSpaced(model.dof(), 0.5, 0.2);
  options.friction_velocity_radps = 0.1;
  SimWorld world(model, options);
  world.reset(q, qd);
  world.step(tau);
  Eigen::VectorXd friction(model.dof());
  for (int i = 0; i < model.dof(); ++i)
    friction(i) = options.joint_damping_Nms(i) * qd(i) + options.joint_friction_Nm(i) * std::tanh(qd(i) / 0.1);
  const Eigen::VectorXd expected = acceleration(model, q, qd, tau - friction);
  const Eigen::VectorXd qdd_bullet = (world.qd() - qd) / world.options().dt_s;
  EXPECT_LT((qdd_bullet - expected).cwiseAbs().maxCoeff(), 1e-6 * (1.0 + expected.cwiseAbs().maxCoeff()));
}

TEST(PerturbedPlant, AnUnperturbedPlantReproducesThePlainWorldBitwise) {
  const RobotModel model = load_urdf(test::lwr_urdf());
  const RobotModel copy = model;
  WorldOptions zero_friction;
  zero_friction.joint_damping_Nms = Eigen::VectorXd::Zero(model.dof());
  zero_friction.joint_friction_Nm = Eigen::VectorXd::Zero(model.dof());
  SimWorld plain(model), perturbed(model, copy, zero_friction);
  std::mt19937 rng(7);
  const Eigen::VectorXd q = test::random_vector(rng, model.dof(), 1.0);
  const Eigen::VectorXd qd = test::random_vector(rng, model.dof(), 0.5);
  plain.reset(q, qd);
  perturbed.reset(q, qd);
  for (int k = 0; k < 500; ++k) {
    const Eigen::VectorXd tau = test::random_vector(rng, model.dof(), 20.0);
    plain.step(tau);
    perturbed.step(tau);
  }
  EXPECT_EQ(plain.q(), perturbed.q());
  EXPECT_EQ(plain.qd(), perturbed.qd());
}

TEST(PerturbedPlant, RejectsAPlantWithAnotherTreeAndBadFrictionSizes) {
  const RobotModel model = load_urdf(test::lwr_urdf());
  const RobotModel pendulum = load_urdf(test::write_file("plant_pendulum.urdf", test::pendulum::double_pendulum_urdf()));
  EXPECT_THROW(SimWorld(model, pendulum), std::invalid_argument);
  WorldOptions options;
  options.joint_damping_Nms = Eigen::VectorXd::Zero(2);
  EXPECT_THROW(SimWorld(model, options), std::invalid_argument);
  options.joint_damping_Nms = -Eigen::VectorXd::Ones(model.dof());
  EXPECT_THROW(SimWorld(model, options), std::invalid_argument);
}

}  // namespace
}  // namespace safeprio::engine
