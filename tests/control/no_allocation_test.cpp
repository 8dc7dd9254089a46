// A control step (priorities + tasks + UF torques, on both evaluation paths)
// performs no heap allocation: every malloc of the measured loop is counted
// (common/malloc_counter.hpp).
#include "safeprio/control/multi_task_controller.hpp"
#include "safeprio/control/priority_profile.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <random>

#include "common/malloc_counter.hpp"

namespace safeprio::control {
namespace {

using test::g_allocations;
using test::g_counting;

struct ViewInverseDynamics final : InverseDynamics {
  const DynamicsView* view = nullptr;
  void inverse_dynamics(const Eigen::VectorXd& qdd, Eigen::VectorXd& tau) override {
    tau.noalias() = view->mass_matrix * qdd;
    tau += view->bias;
  }
};

TEST(NoAllocation, ControlStepOfSevenDofArmWithEveryMetric) {
  if (!SAFEPRIO_COUNT_ALLOCATIONS) GTEST_SKIP() << "sanitizer build: malloc is the sanitizer's";
  constexpr int kDof = 7;
  std::mt19937 gen(3);
  std::normal_distribution<double> normal;
  auto randn = [&](int r, int c) { return Eigen::MatrixXd(Eigen::MatrixXd::NullaryExpr(r, c, [&] { return normal(gen); })); };
  DynamicsView view(kDof, 2, 1, true);
  const Eigen::MatrixXd R = randn(kDof, kDof);
  view.mass_matrix = R * R.transpose() + Eigen::MatrixXd::Identity(kDof, kDof);
  view.q = randn(kDof, 1);
  view.qd = randn(kDof, 1);
  view.bias = randn(kDof, 1);
  for (auto& frame : view.frames) frame.jacobian = randn(3, kDof);
  view.frames[1].jacobian.row(2) = view.frames[1].jacobian.row(0);  // rank 2, like the elbow
  view.orientations[0].jacobian = randn(3, kDof);
  view.orientations[0].rotation = Eigen::Matrix3d(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  view.center_of_mass.jacobian = randn(3, kDof);

  ViewInverseDynamics id;
  id.view = &view;
  for (Metric metric : {Metric::kAuthors, Metric::kInertia, Metric::kIdentity}) {
    for (double lambda : {0.0, 0.01}) {
      for (bool with_id : {false, true}) {
        view.dynamics = with_id ? &id : nullptr;
        std::vector<std::unique_ptr<Task>> tasks;
        tasks.push_back(std::make_unique<CartesianPositionTask>("ee", 0, Eigen::Vector3d(0.1, 0.2, 0.3),
                                                                Eigen::Vector3d::Constant(70), Eigen::Vector3d::Constant(110)));
        tasks.push_back(std::make_unique<CartesianPositionTask>("elbow", 1, Eigen::Vector3d(0.1, 0.2, 0.3),
                                                                Eigen::Vector3d::Constant(40), Eigen::Vector3d::Constant(90)));
        tasks.push_back(std::make_unique<PostureTask>("posture", Eigen::VectorXd::Zero(kDof),
                                                      Eigen::VectorXd::Constant(kDof, 40), Eigen::VectorXd::Constant(kDof, 90)));
        tasks.push_back(std::make_unique<CartesianOrientationTask>("hand", 0, Eigen::Matrix3d::Identity(),
                                                                    Eigen::Vector3d::Constant(40), Eigen::Vector3d::Constant(13)));
        tasks.push_back(std::make_unique<CenterOfMassTask>("com", Eigen::Vector3d(0, 0, 0.5), Eigen::Vector3d::Constant(40),
                                                           Eigen::Vector3d::Constant(13)));
        const TaskTorqueSettings s{metric, lambda, 1e-10};
        MultiTaskController controller(kDof, std::move(tasks), {s, s, s, s, s});
        PriorityProfile profile(5, 5, 20.0);
        profile.set_parameters(Eigen::VectorXd::LinSpaced(25, -14, 14));
        profile.set_time_grid(50, 1e-3);  // the last 50 steps fall back to evaluate
        Eigen::VectorXd alpha(5), u(kDof);

        g_allocations = 0;
        g_counting = true;
        bool ok = true;
        for (int step = 0; step < 100; ++step) {
          view.time_s = step * 1e-3;
          profile.evaluate(view.time_s, alpha);
          profile.evaluate_step(step, alpha);
          ok = controller.compute(view, alpha, u) && ok;
        }
        g_counting = false;
        ASSERT_TRUE(ok);
        EXPECT_EQ(g_allocations.load(), 0)
            << metric_name(metric) << " lambda " << lambda << (with_id ? " with inverse dynamics" : "");
        EXPECT_TRUE(u.allFinite());
      }
    }
  }
}

}  // namespace
}  // namespace safeprio::control
