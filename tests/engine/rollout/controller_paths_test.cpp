// The controller's inverse-dynamics path (u = ID(q, q̇, Σ α_i y_i), no M
// formed) against its mass-matrix path (u = f + Σ α_i M y_i) on the LWR of
// RB1 at random states: the same torque to round-off.
#include "safeprio/control/multi_task_controller.hpp"
#include "safeprio/engine/scenario/scenario_model.hpp"
#include "safeprio/engine/sim/sim_world.hpp"

#include "engine/scenario_support.hpp"

#include <gtest/gtest.h>

#include <random>

namespace safeprio::engine {
namespace {

TEST(ControllerPaths, InverseDynamicsPathEqualsMassMatrixPathOnTheLwr) {
  const ScenarioModel model(load_scenario(testing::scenario_path("rb1")));
  const Scenario& s = model.scenario();
  SimWorld world(model.robot());
  std::vector<std::unique_ptr<control::Task>> tasks;
  std::vector<control::TaskTorqueSettings> settings;
  for (const auto& t : s.tasks) {
    if (t.type == TaskType::kCartesianPosition)
      tasks.push_back(std::make_unique<control::CartesianPositionTask>(t.name, world.request_frame(t.frame), t.target,
                                                                       t.kp, t.kd));
    else
      tasks.push_back(std::make_unique<control::PostureTask>(t.name, t.target, t.kp, t.kd));
    settings.push_back(t.torque);
  }
  control::MultiTaskController controller(model.dof(), std::move(tasks), settings);
  ASSERT_TRUE(controller.supports_inverse_dynamics());

  std::mt19937 gen(17);
  std::uniform_real_distribution<double> angle(-2.0, 2.0), rate(-1.5, 1.5), weight(-0.0025, 0.9975);
  control::DynamicsView lean = world.make_view(), full = world.make_view();
  Eigen::VectorXd q(model.dof()), qd(model.dof()), alpha(controller.task_count());
  Eigen::VectorXd u_id(model.dof()), u_mass(model.dof());
  for (int trial = 0; trial < 50; ++trial) {
    for (int j = 0; j < model.dof(); ++j) {
      q(j) = angle(gen);
      qd(j) = rate(gen);
    }
    for (int i = 0; i < alpha.size(); ++i) alpha(i) = weight(gen);
    world.reset(q, qd);
    world.update_view(lean, controller.view_request(true));
    ASSERT_TRUE(controller.compute(lean, alpha, u_id));
    world.update_view(full);
    full.dynamics = nullptr;  // force the mass-matrix path
    ASSERT_TRUE(controller.compute(full, alpha, u_mass));
    EXPECT_LT((u_id - u_mass).norm(), 1e-12 * u_mass.norm()) << "trial " << trial;
  }
}

}  // namespace
}  // namespace safeprio::engine
