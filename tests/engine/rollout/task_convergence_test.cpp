// The orientation and centre-of-mass tasks, each alone with α = 1 on the
// simulated LWR under gravity and without obstacles, bring their error to
// zero: the target is the value the task quantity has at another
// configuration, so it is reachable.
#include "safeprio/control/multi_task_controller.hpp"
#include "safeprio/engine/model/rigid_body_dynamics.hpp"
#include "safeprio/engine/sim/sim_world.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <numbers>

#include "engine/engine_test_support.hpp"

namespace safeprio::engine {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

LoadOptions no_meshes() {
  LoadOptions options;
  options.load_collision = false;
  return options;
}

Eigen::VectorXd start_q() {
  Eigen::VectorXd q(7);
  q << 0, 90, 0, -90, 0, 90, 0;
  return q * kDeg;
}

Eigen::VectorXd other_q() {
  Eigen::VectorXd q(7);
  q << 20, 60, -15, -70, 25, 50, 10;
  return q * kDeg;
}

// Runs `seconds` with the single task; returns the error norm at the start and at the end.
std::pair<double, double> run_alone(SimWorld& world, std::unique_ptr<control::Task> task, double seconds,
                                    control::Metric metric) {
  std::vector<std::unique_ptr<control::Task>> tasks;
  tasks.push_back(std::move(task));
  control::MultiTaskController controller(world.dof(), std::move(tasks), {control::TaskTorqueSettings{metric, 0.0, 1e-10}});
  auto view = world.make_view();
  world.reset(start_q(), Eigen::VectorXd::Zero(7));
  Eigen::VectorXd u(7), e(3);
  const Eigen::VectorXd alpha = Eigen::VectorXd::Ones(1);
  world.update_view(view);
  controller.task(0).error(view, e);
  const double first = e.norm();
  const int steps = static_cast<int>(seconds / world.options().dt_s);
  for (int k = 0; k < steps; ++k) {
    world.update_view(view, controller.view_request(true));
    EXPECT_TRUE(controller.compute(view, alpha, u));
    world.step(u);
  }
  world.update_view(view);
  controller.task(0).error(view, e);
  return {first, e.norm()};
}

TEST(TaskConvergence, OrientationTaskAloneReachesItsTargetRotation) {
  const RobotModel model = load_urdf(test::lwr_urdf(), no_meshes());
  const int ee = model.link_index("ee");
  const Eigen::Matrix3d target = model.link_pose(ee, other_q()).rotation;
  for (control::Metric metric : {control::Metric::kAuthors, control::Metric::kInertia}) {
    SimWorld world(model);
    const int index = world.request_orientation("ee");
    auto task = std::make_unique<control::CartesianOrientationTask>("ee_orientation", index, target,
                                                                     Eigen::Vector3d::Constant(40), Eigen::Vector3d::Constant(13));
    const auto [first, last] = run_alone(world, std::move(task), 4.0, metric);
    EXPECT_GT(first, 0.3);     // a real rotation to make (rad)
    EXPECT_LT(last, 1e-4) << control::metric_name(metric);
  }
}

TEST(TaskConvergence, CenterOfMassTaskAloneReachesItsTarget) {
  const RobotModel model = load_urdf(test::lwr_urdf(), no_meshes());
  DynamicsWorkspace ws(model);
  forward_kinematics(model, ws, other_q(), Eigen::VectorXd::Zero(7));
  Eigen::Vector3d target, v, jdqd;
  Eigen::Matrix<double, 3, Eigen::Dynamic> j(3, 7);
  center_of_mass_kinematics(model, ws, target, v, j, jdqd);
  for (control::Metric metric : {control::Metric::kAuthors, control::Metric::kInertia}) {
    SimWorld world(model);
    world.request_center_of_mass();
    auto task = std::make_unique<control::CenterOfMassTask>("com", target, Eigen::Vector3d::Constant(40),
                                                            Eigen::Vector3d::Constant(13));
    const auto [first, last] = run_alone(world, std::move(task), 4.0, metric);
    EXPECT_GT(first, 0.02);  // m
    EXPECT_LT(last, 1e-5) << control::metric_name(metric);
  }
}

}  // namespace
}  // namespace safeprio::engine
