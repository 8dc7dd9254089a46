// The multi-task controller on a floating base (MultiTaskController with
// contact rows; docs/ENGINE.md "Floating base: the multi-task controller"),
// on the whole-body iCub standing on both soles, checked against truths that
// do not use its algebra: the constrained forward dynamics of its torques
// (the KKT system of M ν̇ + h = Sᵀ τ + J_cᵀ λ, J_c ν̇ + J̇_c ν = 0, by LU),
// a task's acceleration by finite differences of the engine's kinematics,
// and the pseudo-inverse by an SVD.
#include "safeprio/control/multi_task_controller.hpp"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <Eigen/SVD>

#include <memory>
#include <random>
#include <vector>

#include "engine/standing_support.hpp"

namespace safeprio::engine {
namespace {

// Tasks of the paper's iCub controller plus a CoM and a torso orientation:
// 0 right hand, 1 left hand, 2 right elbow, 3 left elbow, 4 posture, 5 CoM, 6 chest.
struct StandingController {
  test::Standing s;
  std::unique_ptr<control::MultiTaskController> controller;
  control::DynamicsView view;
  Eigen::VectorXd tau;

  /// hold_start: the posture target is the start q0, the CoM target the
  /// start CoM and the gains gentle (ω = 3.2 rad/s, critically damped;
  /// otherwise arbitrary targets and the paper's stiffness, 70 s⁻²).
  explicit StandingController(bool hold_start = false) : tau(Eigen::VectorXd::Zero(s.n)) {
    std::vector<std::unique_ptr<control::Task>> tasks;
    const Eigen::Vector3d kp = Eigen::Vector3d::Constant(hold_start ? 10.0 : 70.0);
    const Eigen::Vector3d kd = Eigen::Vector3d::Constant(hold_start ? 6.3 : 20.0);
    int k = 0;
    for (const char* frame : {"r_hand_dh_frame", "l_hand_dh_frame", "r_elbow_1", "l_elbow_1"}) {
      const int index = s.world.request_frame(frame);
      tasks.push_back(std::make_unique<control::CartesianPositionTask>(
          frame, index, Eigen::Vector3d(0.1 * k, 0.2, 0.3 - 0.05 * k), kp, kd));
      ++k;
    }
    Eigen::Vector3d com_target(0.01, -0.02, 0.55), x, v, a;
    if (hold_start) {
      Eigen::Matrix<double, 3, Eigen::Dynamic> jacobian(3, 6 + s.n);
      DynamicsWorkspace ws = s.world.kinematics();
      center_of_mass_kinematics_floating(s.model, ws, com_target, v, jacobian, a);
    }
    tasks.push_back(std::make_unique<control::PostureTask>("posture", hold_start ? s.q0 : Eigen::VectorXd::Constant(s.n, 0.1),
                                                           Eigen::VectorXd::Constant(s.n, 40.0),
                                                           Eigen::VectorXd::Constant(s.n, 12.0)));
    s.world.request_center_of_mass();
    tasks.push_back(std::make_unique<control::CenterOfMassTask>("com", com_target, kp, kd));
    const int chest = s.world.request_orientation("chest");
    tasks.push_back(std::make_unique<control::CartesianOrientationTask>("chest", chest, Eigen::Matrix3d::Identity(),
                                                                        kp, kd));
    std::vector<control::TaskTorqueSettings> settings(tasks.size());
    controller = std::make_unique<control::MultiTaskController>(s.n, std::move(tasks), std::move(settings), 12);
    view = s.world.make_view();
  }

  // A random state whose velocity keeps the soles still (ν inside N_c).
  void randomize(std::mt19937& rng) {
    BaseState base = s.world.base();
    const Eigen::VectorXd q = test::random_vector(rng, s.n, 0.3);
    s.world.reset(base, q, Eigen::VectorXd::Zero(s.n));
    s.world.floating_dynamics(s.mass, s.bias, s.jc, s.jdot_nu);
    const Eigen::MatrixXd null_space =
        Eigen::MatrixXd::Identity(6 + s.n, 6 + s.n) - s.jc.completeOrthogonalDecomposition().pseudoInverse() * s.jc;
    const Eigen::VectorXd nu = null_space * test::random_vector(rng, 6 + s.n, 0.5);
    base.velocity_mps = nu.head<3>();
    base.omega_radps = nu.segment<3>(3);
    s.world.reset(base, q, nu.tail(s.n));
  }

  Eigen::VectorXd nu() const {
    Eigen::VectorXd out(6 + s.n);
    out << s.world.base().velocity_mps, s.world.base().omega_radps, s.world.qd();
    return out;
  }

  // ν̇ the robot gets from τ under the contacts: the KKT system by full-pivot LU.
  Eigen::VectorXd constrained_acceleration(const Eigen::VectorXd& torques) {
    const int size = 6 + s.n, k = static_cast<int>(view.contact_jdot_nu.size());
    Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(size + k, size + k);
    kkt.topLeftCorner(size, size) = view.mass_matrix;
    kkt.topRightCorner(size, k) = -view.contact_jacobian.transpose();
    kkt.bottomLeftCorner(k, size) = view.contact_jacobian;
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(size + k);
    rhs.head(size) = -view.bias;
    rhs.segment(6, s.n) += torques;
    rhs.tail(k) = -view.contact_jdot_nu;
    return kkt.fullPivLu().solve(rhs).head(size);
  }

  Eigen::VectorXd compute(const Eigen::VectorXd& alpha) {
    s.world.update_view(view);
    EXPECT_TRUE(controller->compute(view, alpha, tau));
    return tau;
  }
};

double scale(const Eigen::VectorXd& v) { return 1.0 + v.cwiseAbs().maxCoeff(); }

TEST(FloatingController, TheViewCarriesTheBaseTheFeetAndFullWidthJacobians) {
  StandingController c;
  std::mt19937 rng(5);
  c.randomize(rng);
  c.s.world.update_view(c.view);
  ASSERT_TRUE(c.view.floating_base);
  EXPECT_EQ(c.view.velocity_dim(), 6 + c.s.n);
  EXPECT_EQ(c.view.contact_rows(), 12);
  const Eigen::VectorXd nu = c.nu();
  // Every frame's velocity is its Jacobian times ν; the soles do not move.
  for (const auto& frame : c.view.frames) EXPECT_LT((frame.jacobian * nu - frame.velocity_mps).norm(), 1e-12);
  EXPECT_LT((c.view.center_of_mass.jacobian * nu - c.view.center_of_mass.velocity_mps).norm(), 1e-12);
  EXPECT_LT((c.view.orientations[0].jacobian * nu - c.view.orientations[0].angular_velocity_radps).norm(), 1e-12);
  EXPECT_LT((c.view.contact_jacobian * nu).norm(), 1e-12);
  EXPECT_EQ(c.view.base_position_m, c.s.world.base().pose.translation_m);
  EXPECT_EQ(c.view.dynamics, nullptr);
  // The floating controller refuses a metric other than the authors'.
  std::vector<std::unique_ptr<control::Task>> tasks;
  tasks.push_back(std::make_unique<control::CenterOfMassTask>("com", Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(),
                                                              Eigen::Vector3d::Ones()));
  std::vector<control::TaskTorqueSettings> settings(1);
  settings[0].metric = control::Metric::kInertia;
  EXPECT_THROW(control::MultiTaskController(c.s.n, std::move(tasks), settings, 12), std::invalid_argument);
}

// Every task on with random α: the torques make the robot accelerate by the
// controller's ν̇* (the constrained dynamics, solved independently), which
// keeps both soles: J_c ν̇ + J̇_c ν = 0.
TEST(FloatingController, BlendedAccelerationIsTheConstrainedDynamicsOfItsTorques) {
  StandingController c;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 5; ++trial) {
    c.randomize(rng);
    Eigen::VectorXd alpha(c.controller->task_count());
    for (auto& a : alpha) a = unit(rng);
    const Eigen::VectorXd tau = c.compute(alpha);
    const Eigen::VectorXd truth = c.constrained_acceleration(tau);
    const Eigen::VectorXd& planned = c.controller->floating_acceleration();
    EXPECT_LT((truth - planned).cwiseAbs().maxCoeff(), 1e-9 * scale(truth)) << "trial " << trial;
    EXPECT_LT((c.view.contact_jacobian * truth + c.view.contact_jdot_nu).cwiseAbs().maxCoeff(),
              1e-9 * scale(c.view.contact_jdot_nu));
    // The predicted contact wrench closes the dynamics: M ν̇ + h = Sᵀ τ + J_cᵀ λ.
    Eigen::VectorXd generalized = c.view.contact_jacobian.transpose() * c.controller->contacts().contact_wrench();
    generalized.tail(c.s.n) += tau;
    const Eigen::VectorXd lhs = c.view.mass_matrix * truth + c.view.bias;
    EXPECT_LT((lhs - generalized).cwiseAbs().maxCoeff(), 1e-9 * scale(lhs));
  }
}

// One task alone (α = e_i): its acceleration is y = (A N_c)⁺ (b − A ν̇_c),
// checked against an SVD pseudo-inverse; the robot's ν̇ meets the task
// exactly when A N_c has full row rank (a hand: J ν̇ + J̇ ν = the task's
// desired acceleration, and by finite differences of the hand's velocity
// along the motion), in the least-squares sense otherwise (the posture: 29
// rows, rank 23 with both soles held), and never moves the soles.
TEST(FloatingController, SingleTaskAccelerationIsAchievedInTheContactConsistentSubspace) {
  StandingController c;
  std::mt19937 rng(17);
  c.randomize(rng);
  const int n = c.s.n, tasks = c.controller->task_count();
  DynamicsWorkspace ws(c.s.model);
  for (int i = 0; i < tasks; ++i) {
    const Eigen::VectorXd alpha = Eigen::VectorXd::Unit(tasks, i);
    const Eigen::VectorXd nu_dot = c.constrained_acceleration(c.compute(alpha));
    const Eigen::MatrixXd& a = c.controller->task_matrix(i);
    const Eigen::VectorXd& b = c.controller->task_vector(i);
    const Eigen::MatrixXd& projector = c.controller->contacts().projector();
    const Eigen::VectorXd nu_dot_c = c.controller->contacts().constraint_acceleration();
    const Eigen::MatrixXd x = a * projector;
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(x, Eigen::ComputeThinU | Eigen::ComputeThinV);
    svd.setThreshold(1e-9);
    const Eigen::VectorXd y = svd.solve(b - a * nu_dot_c);  // minimum-norm least squares
    EXPECT_LT((nu_dot - nu_dot_c - y).cwiseAbs().maxCoeff(), 1e-8 * scale(nu_dot)) << c.controller->task(i).name();
    EXPECT_LT((projector * y - y).norm(), 1e-9 * scale(y));
    const Eigen::VectorXd residual = a * nu_dot - b;
    if (svd.rank() == a.rows()) {
      EXPECT_LT(residual.cwiseAbs().maxCoeff(), 1e-8 * scale(b)) << c.controller->task(i).name();
    } else {
      EXPECT_EQ(i, 4) << "only the posture is rank-deficient";
      EXPECT_EQ(svd.rank(), 6 + n - 12);
      EXPECT_LT((x.transpose() * residual).cwiseAbs().maxCoeff(), 1e-8 * scale(b));
      EXPECT_GT(residual.norm(), 1e-3);  // the legs cannot all follow their targets
    }
    // Finite differences along (ν, ν̇): the right hand's acceleration is its
    // task's (for i = 0), and the soles' linear and angular accelerations are 0.
    const double eps = 1e-6;
    const BodyPoint hand = c.s.model.point("r_hand_dh_frame"), sole = c.s.model.point("r_sole_contact");
    Eigen::Vector3d v[2], w[2], sv[2], position, acc;
    Eigen::Matrix<double, 3, Eigen::Dynamic> jac(3, 6 + n);
    Eigen::Matrix3d rotation;
    const LinkFrame& sole_frame = c.s.model.links()[static_cast<std::size_t>(c.s.model.link_index("r_sole_contact"))];
    for (int side = 0; side < 2; ++side) {
      BaseState base;
      Eigen::VectorXd q, qd;
      test::advance(c.s.world.base(), c.s.world.q(), c.s.world.qd(), nu_dot, side ? eps : -eps, base, q, qd);
      forward_kinematics_floating(c.s.model, ws, base, q, qd);
      point_kinematics_floating(c.s.model, ws, hand, position, v[side], jac, acc);
      point_kinematics_floating(c.s.model, ws, sole, position, sv[side], jac, acc);
      frame_orientation_kinematics_floating(c.s.model, ws, sole.body, sole_frame.in_body.rotation, rotation, w[side],
                                            jac, acc);
    }
    const Eigen::Vector3d hand_acc = (v[1] - v[0]) / (2 * eps);
    EXPECT_LT(((sv[1] - sv[0]) / (2 * eps)).norm(), 1e-5) << c.controller->task(i).name();
    EXPECT_LT(((w[1] - w[0]) / (2 * eps)).norm(), 1e-5) << c.controller->task(i).name();
    if (i == 0) {
      const control::FrameState& f = c.view.frames[0];
      const Eigen::Vector3d desired = b + f.jdot_qdot_mps2;  // K_p (x_d − x) − K_d ẋ
      EXPECT_LT((hand_acc - desired).norm(), 1e-5 * scale(desired));
    }
  }
}

// Soft priorities weigh contact-consistent torques: τ(α) = τ(0) + Σ α_i (τ(e_i) − τ(0)),
// and τ(0) is the gravity compensation (ν̇* = ν̇_c).
TEST(FloatingController, TorquesAreAffineInThePrioritiesAroundTheGravityCompensation) {
  StandingController c;
  std::mt19937 rng(23);
  c.randomize(rng);
  const int tasks = c.controller->task_count();
  const Eigen::VectorXd tau0 = c.compute(Eigen::VectorXd::Zero(tasks));
  EXPECT_EQ(c.controller->floating_acceleration(), c.controller->contacts().constraint_acceleration());
  Eigen::VectorXd alpha(tasks), expected = tau0;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < tasks; ++i) {
    alpha[i] = unit(rng);
    expected += alpha[i] * (c.compute(Eigen::VectorXd::Unit(tasks, i)) - tau0);
  }
  const Eigen::VectorXd tau = c.compute(alpha);
  EXPECT_LT((tau - expected).cwiseAbs().maxCoeff(), 1e-9 * scale(tau));
}

// Closed loop in Bullet: standing, the right hand reaches 5 cm forward and
// up while the CoM task (α = 1) holds the CoM and the posture (α = 0.1) the
// rest; the soft blend settles on a compromise (measured after 3 s: the hand
// 2.3 cm from its target, the CoM 2.2 cm from its start) with both soles
// loaded and still. (With the paper's
// 70 s⁻² on a 14 cm error the blended whole-body acceleration asks the
// left sole to pull on the ground at the first step: it lifts, and the
// robot falls; the balance constraints are there to reject such priorities.)
TEST(FloatingController, StandingRobotReachesWithItsHandAndKeepsItsFeet) {
  StandingController c(/*hold_start=*/true);
  c.s.world.update_view(c.view);
  const Eigen::Vector3d hand0 = c.view.frames[0].position_m;
  const Eigen::Vector3d com0 = c.view.center_of_mass.position_m;
  auto& hand = static_cast<control::CartesianPositionTask&>(c.controller->task(0));
  const Eigen::Vector3d target = hand0 + Eigen::Vector3d(-0.05, 0.0, 0.05);  // root_link: x backward
  hand.set_reference(target, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  Eigen::VectorXd alpha = Eigen::VectorXd::Zero(7);
  alpha << 1, 0, 0, 0, 0.1, 1, 0;
  const Eigen::Vector3d sole0 = point_position(c.s.world.kinematics(), c.s.model.point("r_sole_contact"));
  double least_normal = 1e9;
  for (int k = 0; k < 3000; ++k) {
    c.compute(alpha);
    c.s.world.step(c.tau);
    least_normal = std::min({least_normal, c.s.world.foot_wrench(0).normal_N, c.s.world.foot_wrench(1).normal_N});
  }
  c.s.world.update_view(c.view);
  EXPECT_LT((c.view.frames[0].position_m - target).norm(), 0.5 * (hand0 - target).norm());
  EXPECT_LT((c.view.center_of_mass.position_m - com0).norm(), 0.03);
  EXPECT_LT(c.s.world.qd().norm(), 0.3);
  EXPECT_GT(least_normal, 100.0);
  EXPECT_LT((point_position(c.s.world.kinematics(), c.s.model.point("r_sole_contact")) - sole0).norm(), 1e-4);
}

}  // namespace
}  // namespace safeprio::engine
