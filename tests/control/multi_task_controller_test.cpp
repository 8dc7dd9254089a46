#include "safeprio/control/multi_task_controller.hpp"

#include "control/planar_arm.hpp"

#include <Eigen/Dense>
#include <gtest/gtest.h>

namespace safeprio::control {
namespace {

using testing::PlanarArm;

const Eigen::Vector3d kTarget(0.3, 0.8, 0.0);

MultiTaskController two_link_controller(Metric metric = Metric::kAuthors, double lambda = 0.0) {
  std::vector<std::unique_ptr<Task>> tasks;
  tasks.push_back(std::make_unique<CartesianPositionTask>("tip", 0, kTarget, Eigen::Vector3d::Constant(70),
                                                          Eigen::Vector3d::Constant(110)));
  tasks.push_back(std::make_unique<PostureTask>("posture", Eigen::Vector2d(0.5, 0.5), Eigen::Vector2d(40, 40),
                                                Eigen::Vector2d(90, 90)));
  const TaskTorqueSettings s{metric, lambda, 1e-10};
  return MultiTaskController(2, std::move(tasks), {s, s});
}

TEST(MultiTaskController, HandComputedTwoLinkTorque) {
  const PlanarArm arm;
  DynamicsView view;
  arm.fill(0.3, 1.2, 0.4, -0.2, view);
  MultiTaskController controller = two_link_controller();
  Eigen::VectorXd u(2);
  ASSERT_TRUE(controller.compute(view, Eigen::Vector2d(0.3, 0.7), u));

  // Tip task: the z row of J is zero, so J⁺ b = J_xy⁻¹ b_xy, and u_1 = M J_xy⁻¹ b_xy.
  const auto& tip = view.frames[0];
  const Eigen::Vector2d b_xy =
      (70 * (kTarget - tip.position_m) - 110 * tip.velocity_mps - tip.jdot_qdot_mps2).head<2>();
  const Eigen::Matrix2d J_xy = tip.jacobian.topRows<2>();
  const Eigen::Vector2d u_tip = view.mass_matrix * J_xy.inverse() * b_xy;
  // Posture: u_2 = M (K_p (q_d − q) − K_d q̇).
  const Eigen::Vector2d b_posture = 40 * (Eigen::Vector2d(0.5, 0.5) - view.q) - 90 * view.qd;
  const Eigen::Vector2d u_posture = view.mass_matrix * b_posture;
  const Eigen::Vector2d expected = 0.3 * u_tip + 0.7 * u_posture + view.bias;
  EXPECT_LT((u - expected).norm(), 1e-10 * expected.norm());
  EXPECT_LT((controller.task_torque(0) - u_tip).norm(), 1e-10 * u_tip.norm());
}

TEST(MultiTaskController, ZeroPrioritiesLeaveGravityCompensation) {
  const PlanarArm arm;
  DynamicsView view;
  arm.fill(-0.7, 0.4, 0.0, 0.0, view);
  MultiTaskController controller = two_link_controller();
  Eigen::VectorXd u(2);
  ASSERT_TRUE(controller.compute(view, Eigen::Vector2d::Zero(), u));
  EXPECT_EQ(u, view.bias);
}

TEST(MultiTaskController, SingleTaskImposesTheTaskSpaceDynamics) {
  // With α = 1 on the tip task the closed loop is ẍ = K_p e − K_d ẋ exactly.
  const PlanarArm arm;
  DynamicsView view;
  arm.fill(0.9, -1.3, -0.6, 0.9, view);
  for (Metric metric : {Metric::kAuthors, Metric::kInertia, Metric::kIdentity}) {
    MultiTaskController controller = two_link_controller(metric);
    Eigen::VectorXd u(2);
    ASSERT_TRUE(controller.compute(view, Eigen::Vector2d(1.0, 0.0), u));
    const Eigen::Vector2d qdd = view.mass_matrix.llt().solve(u - view.bias);
    const auto& tip = view.frames[0];
    const Eigen::Vector3d xdd = tip.jacobian * qdd + tip.jdot_qdot_mps2;
    const Eigen::Vector3d wanted = 70 * (kTarget - tip.position_m) - 110 * tip.velocity_mps;
    EXPECT_LT((xdd - wanted).norm(), 1e-9 * wanted.norm()) << metric_name(metric);
  }
}

TEST(MultiTaskController, ClosedLoopTwoLinkFollowsTheLinearTaskSpaceSolution) {
  // Started at rest, each axis of the tip error obeys ë = −K_p e − K_d ė,
  // e(t) = e₀ (s₂ e^{s₁t} − s₁ e^{s₂t}) / (s₂ − s₁) with s₁,₂ the roots of
  // s² + K_d s + K_p (the RB gains 70, 110: overdamped, slow pole −0.64 /s).
  const PlanarArm arm;
  DynamicsView view;
  double q1 = 0.1, q2 = 1.4, qd1 = 0.0, qd2 = 0.0;
  arm.fill(q1, q2, qd1, qd2, view);
  const Eigen::Vector3d e0 = kTarget - view.frames[0].position_m;
  MultiTaskController controller = two_link_controller();
  Eigen::VectorXd u(2);
  const double dt = 1e-4, duration = 5.0;
  for (int step = 0; step < static_cast<int>(duration / dt); ++step) {  // semi-implicit Euler
    ASSERT_TRUE(controller.compute(view, Eigen::Vector2d(1.0, 0.0), u));
    const Eigen::Vector2d qdd = view.mass_matrix.llt().solve(u - view.bias);
    qd1 += dt * qdd(0);
    qd2 += dt * qdd(1);
    q1 += dt * qd1;
    q2 += dt * qd2;
    arm.fill(q1, q2, qd1, qd2, view);
  }
  const double disc = std::sqrt(110.0 * 110.0 - 4 * 70.0);
  const double s1 = (-110.0 + disc) / 2, s2 = (-110.0 - disc) / 2;
  const double decay = (s2 * std::exp(s1 * duration) - s1 * std::exp(s2 * duration)) / (s2 - s1);
  const Eigen::Vector3d e = kTarget - view.frames[0].position_m;
  EXPECT_LT((e - decay * e0).norm(), 1e-3 * e0.norm()) << "e " << e.transpose() << " predicted "
                                                      << (decay * e0).transpose();
  EXPECT_GT(e.norm(), 0.01 * e0.norm());  // the slow pole really is slow
}

// Inverse dynamics of a filled view, M q̈ + f, as a simulator would offer it;
// counts its calls.
struct ViewInverseDynamics final : InverseDynamics {
  const DynamicsView* view = nullptr;
  int calls = 0;
  void inverse_dynamics(const Eigen::VectorXd& qdd, Eigen::VectorXd& tau) override {
    ++calls;
    tau = view->mass_matrix * qdd + view->bias;
  }
};

// The frames whose Jacobians compute() reads: those of the Cartesian tasks
// with α ≠ 0, and every frame no task reads (the request never hides a
// frame from another reader).
TEST(MultiTaskController, RequestsTheJacobiansOfTheTasksThatAreOn) {
  std::vector<std::unique_ptr<Task>> tasks;
  const Eigen::Vector3d gain = Eigen::Vector3d::Constant(10);
  tasks.push_back(std::make_unique<CartesianPositionTask>("a", 2, kTarget, gain, gain));
  tasks.push_back(std::make_unique<PostureTask>("posture", Eigen::Vector2d(0.5, 0.5), Eigen::Vector2d(40, 40),
                                                Eigen::Vector2d(90, 90)));
  tasks.push_back(std::make_unique<CartesianPositionTask>("b", 0, kTarget, gain, gain));
  tasks.push_back(std::make_unique<CartesianPositionTask>("far", 70, kTarget, gain, gain));  // beyond the mask
  const MultiTaskController controller(2, std::move(tasks), std::vector<TaskTorqueSettings>(4));
  const std::uint64_t others = ~((std::uint64_t{1} << 2) | std::uint64_t{1});
  ViewRequest request;
  controller.request_frames(Eigen::Vector4d(0.0, 0.5, 0.0, 0.0), request);
  EXPECT_EQ(request.frame_jacobians, others);
  controller.request_frames(Eigen::Vector4d(0.2, 0.0, 0.0, 0.0), request);
  EXPECT_EQ(request.frame_jacobians, others | std::uint64_t{1} << 2);
  controller.request_frames(Eigen::Vector4d(0.0, 0.0, -0.1, 1.0), request);
  EXPECT_EQ(request.frame_jacobians, others | std::uint64_t{1});
  EXPECT_EQ(ViewRequest{}.frame_jacobians, ~std::uint64_t{0});  // by default every frame
}

TEST(MultiTaskController, InverseDynamicsPathEqualsMassMatrixPath) {
  const PlanarArm arm;
  DynamicsView view;
  arm.fill(0.3, 1.2, 0.4, -0.2, view);
  for (double lambda : {0.0, 0.05}) {
    MultiTaskController controller = two_link_controller(Metric::kAuthors, lambda);
    ASSERT_TRUE(controller.supports_inverse_dynamics());
    EXPECT_FALSE(controller.view_request(true).mass_matrix);
    EXPECT_FALSE(controller.view_request(true).bias);
    EXPECT_TRUE(controller.view_request(false).mass_matrix);
    const Eigen::Vector2d alpha(0.3, 0.7);
    Eigen::VectorXd via_mass(2), via_id(2);
    ASSERT_TRUE(controller.compute(view, alpha, via_mass));
    ViewInverseDynamics id;
    id.view = &view;
    DynamicsView with_id = view;
    with_id.dynamics = &id;
    ASSERT_TRUE(controller.compute(with_id, alpha, via_id));
    EXPECT_EQ(id.calls, 1);  // one Newton–Euler pass for all tasks
    EXPECT_LT((via_id - via_mass).norm(), 1e-12 * via_mass.norm()) << "lambda " << lambda;
    // u_i = M y_i, task by task.
    EXPECT_LT((view.mass_matrix * controller.task_acceleration(0) -
               (via_mass - view.bias - 0.7 * view.mass_matrix * controller.task_acceleration(1)) / 0.3)
                  .norm(),
              1e-10 * via_mass.norm());
  }
}

TEST(MultiTaskController, OtherMetricsIgnoreTheInverseDynamicsAndNeedTheMassMatrix) {
  const PlanarArm arm;
  DynamicsView view;
  arm.fill(0.3, 1.2, 0.4, -0.2, view);
  MultiTaskController controller = two_link_controller(Metric::kInertia);
  EXPECT_FALSE(controller.supports_inverse_dynamics());
  EXPECT_TRUE(controller.view_request(true).mass_matrix);
  EXPECT_TRUE(controller.view_request(true).bias);
  ViewInverseDynamics id;
  id.view = &view;
  view.dynamics = &id;
  Eigen::VectorXd u(2);
  ASSERT_TRUE(controller.compute(view, Eigen::Vector2d(0.3, 0.7), u));
  EXPECT_EQ(id.calls, 0);
}

TEST(MultiTaskController, RejectsMismatchedSettings) {
  std::vector<std::unique_ptr<Task>> tasks;
  tasks.push_back(std::make_unique<PostureTask>("p", Eigen::Vector2d::Zero(), Eigen::Vector2d::Ones(),
                                                Eigen::Vector2d::Ones()));
  EXPECT_THROW(MultiTaskController(2, std::move(tasks), {}), std::invalid_argument);
}

TEST(MultiTaskController, NonPositiveDefiniteInertiaIsReported) {
  const PlanarArm arm;
  DynamicsView view;
  arm.fill(0.3, 1.2, 0.0, 0.0, view);
  view.mass_matrix(0, 0) = -1.0;
  MultiTaskController controller = two_link_controller(Metric::kInertia);
  Eigen::VectorXd u(2);
  EXPECT_FALSE(controller.compute(view, Eigen::Vector2d(1.0, 1.0), u));
}

}  // namespace
}  // namespace safeprio::control
