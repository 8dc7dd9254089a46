// Orientation and centre-of-mass kinematics (rigid_body_dynamics.hpp) against
// finite differences, closed forms and the Newton–Euler gravity torque, and
// the base pose of the model against a hand-placed world.
#include "safeprio/engine/model/rigid_body_dynamics.hpp"

#include "safeprio/control/task.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>

#include "engine/engine_test_support.hpp"

namespace safeprio::engine {
namespace {

using Jacobian = Eigen::Matrix<double, 3, Eigen::Dynamic>;

// Column j: difference(q + h e_j, q − h e_j) / 2h.
template <class F>
Jacobian central_columns(const Eigen::VectorXd& q, double h, F&& difference) {
  Jacobian out(3, q.size());
  for (Eigen::Index j = 0; j < q.size(); ++j) {
    Eigen::VectorXd qp = q, qm = q;
    qp(j) += h;
    qm(j) -= h;
    out.col(j) = difference(qp, qm) / (2 * h);
  }
  return out;
}

struct Orientation {
  Eigen::Matrix3d rotation;
  Eigen::Vector3d omega;
  Jacobian jacobian;
  Eigen::Vector3d jdot_qdot;
};

Orientation orientation_at(const RobotModel& model, int body, const Eigen::Matrix3d& in_body, const Eigen::VectorXd& q,
                           const Eigen::VectorXd& qd) {
  DynamicsWorkspace ws(model);
  forward_kinematics(model, ws, q, qd);
  Orientation o;
  o.jacobian.resize(3, model.dof());
  frame_orientation_kinematics(model, ws, body, in_body, o.rotation, o.omega, o.jacobian, o.jdot_qdot);
  return o;
}

struct Com {
  Eigen::Vector3d position, velocity, jdot_qdot;
  Jacobian jacobian;
};

Com com_at(const RobotModel& model, const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  DynamicsWorkspace ws(model);
  forward_kinematics(model, ws, q, qd);
  Com c;
  c.jacobian.resize(3, model.dof());
  center_of_mass_kinematics(model, ws, c.position, c.velocity, c.jacobian, c.jdot_qdot);
  return c;
}

// Every link of the branchy tree (oblique and prismatic joints, two
// branches) and of the LWR, at random states.
std::vector<RobotModel> models() {
  std::vector<RobotModel> out;
  out.push_back(test::branchy_model());
  out.push_back(load_urdf(test::lwr_urdf()));
  return out;
}

TEST(FrameOrientationKinematics, JacobianAndJdotQdotMatchFiniteDifferences) {
  std::mt19937 rng(11);
  for (const RobotModel& model : models()) {
    const int n = model.dof();
    for (const LinkFrame& link : model.links()) {
      const Eigen::VectorXd q = test::random_vector(rng, n, 1.0);
      const Eigen::VectorXd qd = test::random_vector(rng, n, 1.5);
      const Orientation o = orientation_at(model, link.body, link.in_body.rotation, q, qd);
      EXPECT_LT((o.omega - o.jacobian * qd).norm(), 1e-12) << link.name;
      // Column j: the rotation vector of R(q + h e_j) R(q)ᵀ over h (central).
      const Jacobian numeric = central_columns(q, 1e-6, [&](const Eigen::VectorXd& qp, const Eigen::VectorXd& qm) {
        const Eigen::Matrix3d rp = orientation_at(model, link.body, link.in_body.rotation, qp, qd).rotation;
        const Eigen::Matrix3d rm = orientation_at(model, link.body, link.in_body.rotation, qm, qd).rotation;
        return Eigen::Vector3d(control::rotation_log(rp * rm.transpose()));
      });
      EXPECT_LT((numeric - o.jacobian).cwiseAbs().maxCoeff(), 1e-6) << model.name() << " " << link.name;
      // J̇ q̇ = d/dt (J q̇) along q(t) = q + t q̇ with q̇ held.
      const double dt = 1e-5;
      const Eigen::Vector3d wp = orientation_at(model, link.body, link.in_body.rotation, q + dt * qd, qd).jacobian * qd;
      const Eigen::Vector3d wm = orientation_at(model, link.body, link.in_body.rotation, q - dt * qd, qd).jacobian * qd;
      EXPECT_LT(((wp - wm) / (2 * dt) - o.jdot_qdot).cwiseAbs().maxCoeff(), 1e-5) << model.name() << " " << link.name;
    }
  }
}

TEST(CenterOfMassKinematics, JacobianAndJdotQdotMatchFiniteDifferences) {
  std::mt19937 rng(12);
  for (const RobotModel& model : models()) {
    const int n = model.dof();
    for (int trial = 0; trial < 5; ++trial) {
      const Eigen::VectorXd q = test::random_vector(rng, n, 1.0);
      const Eigen::VectorXd qd = test::random_vector(rng, n, 1.5);
      const Com c = com_at(model, q, qd);
      EXPECT_LT((c.velocity - c.jacobian * qd).norm(), 1e-12);
      const Jacobian numeric = central_columns(q, 1e-6, [&](const Eigen::VectorXd& qp, const Eigen::VectorXd& qm) {
        return Eigen::Vector3d(com_at(model, qp, qd).position - com_at(model, qm, qd).position);
      });
      EXPECT_LT((numeric - c.jacobian).cwiseAbs().maxCoeff(), 1e-6) << model.name();
      const double dt = 1e-5;
      const Eigen::Vector3d vp = com_at(model, q + dt * qd, qd).jacobian * qd;
      const Eigen::Vector3d vm = com_at(model, q - dt * qd, qd).jacobian * qd;
      EXPECT_LT(((vp - vm) / (2 * dt) - c.jdot_qdot).cwiseAbs().maxCoeff(), 1e-5) << model.name();
    }
  }
}

TEST(CenterOfMassKinematics, DoublePendulumMatchesItsMasses) {
  using namespace test::pendulum;
  const RobotModel model = test::double_pendulum();
  std::mt19937 rng(13);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = test::random_vector(rng, 2, 3.0);
    const Com c = com_at(model, q, Eigen::VectorXd::Zero(2));
    // Links along their x axes, lifted by positive angles, shoulder at z = 1.
    const Eigen::Vector3d c1(kC1 * std::cos(q(0)), 0, 1 + kC1 * std::sin(q(0)));
    const Eigen::Vector3d c2(kL1 * std::cos(q(0)) + kC2 * std::cos(q(0) + q(1)), 0,
                             1 + kL1 * std::sin(q(0)) + kC2 * std::sin(q(0) + q(1)));
    EXPECT_LT((c.position - (kM1 * c1 + kM2 * c2) / (kM1 + kM2)).norm(), 1e-12);
  }
}

// Gravity torque from Newton–Euler is −Σ m_i J_iᵀ g = −M J_cᵀ g: the masses
// and the CoM Jacobian against an independent algorithm.
TEST(CenterOfMassKinematics, JacobianTimesTotalMassIsTheGravityTorque) {
  std::mt19937 rng(14);
  const Eigen::Vector3d g(0.3, -1.1, -9.81);
  for (const RobotModel& model : models()) {
    const int n = model.dof();
    DynamicsWorkspace ws(model);
    Eigen::VectorXd bias(n);
    for (int trial = 0; trial < 5; ++trial) {
      const Eigen::VectorXd q = test::random_vector(rng, n, 1.0);
      forward_kinematics(model, ws, q, Eigen::VectorXd::Zero(n));
      bias_forces(model, ws, g, bias);
      const Com c = com_at(model, q, Eigen::VectorXd::Zero(n));
      const Eigen::VectorXd expected = -model.total_mass_kg() * c.jacobian.transpose() * g;
      EXPECT_LT((bias - expected).cwiseAbs().maxCoeff(), 1e-9 * (1 + bias.cwiseAbs().maxCoeff())) << model.name();
    }
  }
}

// A model whose base stands at a pose T moves exactly as the base-at-origin
// model seen through T: positions, orientations, Jacobians and the CoM.
TEST(BasePose, EverythingIsTheOriginModelSeenThroughTheBasePose) {
  const RobotModel origin = test::branchy_model();
  RobotModel placed = test::branchy_model();
  const Pose base{Eigen::AngleAxisd(2.0, Eigen::Vector3d(0.2, -0.5, 0.8).normalized()).toRotationMatrix(),
                  Eigen::Vector3d(0.4, -1.2, 0.7)};
  placed.set_base_pose(base);
  std::mt19937 rng(15);
  const int n = origin.dof();
  const Eigen::VectorXd q = test::random_vector(rng, n, 1.0);
  const Eigen::VectorXd qd = test::random_vector(rng, n, 1.0);
  for (const LinkFrame& link : origin.links()) {
    const Orientation a = orientation_at(origin, link.body, link.in_body.rotation, q, qd);
    const Orientation b = orientation_at(placed, link.body, link.in_body.rotation, q, qd);
    EXPECT_LT((b.rotation - base.rotation * a.rotation).norm(), 1e-12);
    EXPECT_LT((b.jacobian - base.rotation * a.jacobian).norm(), 1e-12);
    EXPECT_LT((b.jdot_qdot - base.rotation * a.jdot_qdot).norm(), 1e-12);
    const Pose pa = origin.link_pose(origin.link_index(link.name), q);
    const Pose pb = placed.link_pose(placed.link_index(link.name), q);
    EXPECT_LT((pb.translation_m - base.apply(pa.translation_m)).norm(), 1e-12) << link.name;
  }
  const Com a = com_at(origin, q, qd), b = com_at(placed, q, qd);
  EXPECT_LT((b.position - base.apply(a.position)).norm(), 1e-12);
  EXPECT_LT((b.jacobian - base.rotation * a.jacobian).norm(), 1e-12);
  // Joint-space dynamics do not depend on where the base stands once gravity
  // is turned with it.
  DynamicsWorkspace wa(origin), wb(placed);
  forward_kinematics(origin, wa, q, qd);
  forward_kinematics(placed, wb, q, qd);
  Eigen::MatrixXd ma(n, n), mb(n, n);
  mass_matrix(origin, wa, ma);
  mass_matrix(placed, wb, mb);
  EXPECT_LT((ma - mb).cwiseAbs().maxCoeff(), 1e-12);
  Eigen::VectorXd fa(n), fb(n);
  const Eigen::Vector3d g(0, 0, -9.81);
  bias_forces(origin, wa, base.rotation.transpose() * g, fa);
  bias_forces(placed, wb, g, fb);
  EXPECT_LT((fa - fb).cwiseAbs().maxCoeff(), 1e-11);
  // A point on the base itself.
  EXPECT_LT((point_position(wb, BodyPoint{-1, Eigen::Vector3d(0.1, 0.2, 0.3)}) - base.apply(Eigen::Vector3d(0.1, 0.2, 0.3))).norm(),
            1e-15);
}

}  // namespace
}  // namespace safeprio::engine
