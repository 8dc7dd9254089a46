#include "safeprio/engine/model/rigid_body_dynamics.hpp"

#include "safeprio/engine/model/sin_cos.hpp"

#include <Eigen/Geometry>

#include <cmath>

// The kernels every control step runs (forward kinematics, Newton–Euler,
// point kinematics) are compiled twice, for x86-64 with AVX2 and for the
// x86-64 baseline, and the dynamic loader picks one for the CPU (GCC's
// target_clones, an ifunc). AVX2 brings no fused multiply-add (FMA is a
// separate extension) and GCC reassociates no floating-point sum without
// -ffast-math, so both versions perform the same IEEE operations in the same
// order and give the same bits (tests/engine/rollout/icub_bitwise_itest.cpp
// holds for either); the wider registers only pack more of them per
// instruction. Elsewhere the attribute is empty.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__AVX2__)
#define SAFEPRIO_KERNEL __attribute__((target_clones("avx2", "default")))
#else
#define SAFEPRIO_KERNEL
#endif

namespace safeprio::engine {
namespace {

Eigen::Matrix3d point_mass_inertia(double mass, const Eigen::Vector3d& r) {
  return mass * (r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose());
}

// Newton–Euler with the given joint accelerations (nullptr: q̈ = 0, which
// reuses the velocity-product accelerations forward_kinematics cached).
// `base` is the root bodies' parent: the fixed base at rest (all accelerations
// zero, offset 0) or the free base (its accelerations set, offset 6; its own
// inertial wrench and its children's land in tau[0..5] as the force and the
// moment about its origin, world axes).
[[gnu::always_inline]] inline void newton_euler_pass(const RobotModel& model, DynamicsWorkspace& ws,
                                                     const Eigen::Vector3d& gravity, const Eigen::VectorXd* qdd,
                                                     Eigen::VectorXd& tau, BodyState& base, int offset) {
  const int n = model.dof();
  auto& bodies = ws.bodies;
  for (int i = 0; i < n; ++i) {
    BodyState& s = bodies[static_cast<std::size_t>(i)];
    if (qdd == nullptr) {
      s.alpha = s.alpha_bias;
      s.accel = s.accel_bias;
    } else {
      const Body& body = model.body(i);
      const double qddi = (*qdd)[offset + i];
      const BodyState& p = body.parent >= 0 ? bodies[static_cast<std::size_t>(body.parent)] : base;
      // The accelerations are forward_kinematics' velocity-product terms
      // (q̈ = 0) plus what q̈ adds, which propagates without the velocity
      // products: δα = δα_p + z q̈ (revolute), δa = δa_p + δα_p × r (+ z q̈, prismatic).
      const Eigen::Vector3d delta_alpha_p = p.alpha - p.alpha_bias, delta_accel_p = p.accel - p.accel_bias;
      const Eigen::Vector3d r = s.origin_m - p.origin_m;
      s.accel = s.accel_bias + delta_accel_p + delta_alpha_p.cross(r);
      if (body.type == JointType::kRevolute) {
        s.alpha = s.alpha_bias + delta_alpha_p + s.axis * qddi;
      } else {
        s.alpha = s.alpha_bias + delta_alpha_p;
        s.accel += s.axis * qddi;
      }
    }
    s.force.setZero();
    s.moment.setZero();
  }
  for (int i = n - 1; i >= 0; --i) {
    const Body& body = model.body(i);
    BodyState& s = bodies[static_cast<std::size_t>(i)];
    const double m = body.mass.mass_kg;
    const Eigen::Vector3d rc = s.com_m - s.origin_m;
    const Eigen::Vector3d accel_com =
        s.accel + s.alpha.cross(rc) + s.omega_radps.cross(s.omega_radps.cross(rc)) - gravity;
    const Eigen::Vector3d f = m * accel_com;
    s.force += f;
    // I ω̇ + ω × I ω with I = R I_b Rᵀ, evaluated in the body frame (cheaper
    // than forming I): R (I_b ω̇_b + ω_b × I_b ω_b).
    const Eigen::Matrix3d& inertia = body.mass.inertia_kgm2;
    const Eigen::Vector3d alpha_body = s.rotation.transpose() * s.alpha;
    const Eigen::Vector3d omega_body = s.rotation.transpose() * s.omega_radps;
    const Eigen::Vector3d euler_body = inertia * alpha_body + omega_body.cross(inertia * omega_body);
    s.moment += s.rotation * euler_body + rc.cross(f);
    tau[offset + i] = body.type == JointType::kRevolute ? s.axis.dot(s.moment) : s.axis.dot(s.force);
    if (body.parent >= 0) {
      BodyState& p = bodies[static_cast<std::size_t>(body.parent)];
      p.force += s.force;
      p.moment += s.moment + (s.origin_m - p.origin_m).cross(s.force);
    } else if (offset != 0) {
      base.force += s.force;
      base.moment += s.moment + (s.origin_m - base.origin_m).cross(s.force);
    }
  }
}

SAFEPRIO_KERNEL void newton_euler(const RobotModel& model, DynamicsWorkspace& ws, const Eigen::Vector3d& gravity,
                                  const Eigen::VectorXd* qdd, Eigen::VectorXd& tau) {
  BodyState& base = ws.fixed_base;  // at rest, at its pose (all accelerations zero); the pass only reads it
  base.origin_m = model.base_pose().translation_m;
  newton_euler_pass(model, ws, gravity, qdd, tau, base, 0);
}

// The free base's own inertial wrench (the children's is added by the pass):
// f = m (a + α × r + ω × (ω × r) − g), n = R (I_b α_b + ω_b × I_b ω_b) + r × f.
SAFEPRIO_KERNEL void newton_euler_floating(const RobotModel& model, DynamicsWorkspace& ws,
                                           const Eigen::Vector3d& gravity, const Eigen::VectorXd* nu_dot,
                                           Eigen::VectorXd& tau) {
  BodyState& base = ws.base;
  base.accel_bias.setZero();
  base.alpha_bias.setZero();
  if (nu_dot == nullptr) {
    base.accel.setZero();
    base.alpha.setZero();
  } else {
    base.accel = nu_dot->head<3>();
    base.alpha = nu_dot->segment<3>(3);
  }
  const MassProperties& mass = model.base_mass();
  const Eigen::Vector3d rc = base.com_m - base.origin_m;
  const Eigen::Vector3d& w = base.omega_radps;
  base.force = mass.mass_kg * (base.accel + base.alpha.cross(rc) + w.cross(w.cross(rc)) - gravity);
  const Eigen::Vector3d alpha_body = base.rotation.transpose() * base.alpha;
  const Eigen::Vector3d omega_body = base.rotation.transpose() * w;
  base.moment = base.rotation * (mass.inertia_kgm2 * alpha_body + omega_body.cross(mass.inertia_kgm2 * omega_body)) +
                rc.cross(base.force);
  newton_euler_pass(model, ws, gravity, nu_dot, tau, base, 6);
  tau.head<3>() = base.force;
  tau.segment<3>(3) = base.moment;
}

}  // namespace

DynamicsWorkspace::DynamicsWorkspace(const RobotModel& model)
    : joints(static_cast<std::size_t>(model.dof())),
      bodies(static_cast<std::size_t>(model.dof())),
      sin_q(static_cast<std::size_t>(model.dof())),
      cos_q(static_cast<std::size_t>(model.dof())),
      q(Eigen::VectorXd::Zero(model.dof())),
      qd(Eigen::VectorXd::Zero(model.dof())),
      base_rows(6, model.dof()),
      point_jacobian(3, model.dof()) {
  for (int i = 0; i < model.dof(); ++i) {
    const Body& body = model.body(i);
    JointKinematics& j = joints[static_cast<std::size_t>(i)];
    Eigen::Matrix3d k;
    k << 0.0, -body.axis.z(), body.axis.y(), body.axis.z(), 0.0, -body.axis.x(), -body.axis.y(), body.axis.x(), 0.0;
    j.rotation_in_parent = body.rotation_in_parent;
    j.rotation_k = body.rotation_in_parent * k;
    j.rotation_k2 = j.rotation_k * k;
    j.axis_in_parent = body.rotation_in_parent * body.axis;
  }
}

namespace {

// The recursion over the joints from `base`, the root bodies' parent (its
// pose, velocity and velocity-product accelerations given).
[[gnu::always_inline]] inline void forward_kinematics_pass(const RobotModel& model, DynamicsWorkspace& ws,
                                                           const BodyState& base, const Eigen::VectorXd& q,
                                                           const Eigen::VectorXd& qd) {
  const int n = model.dof();
  // The joints' sines and cosines first: independent of each other, they
  // overlap in the pipeline instead of lengthening every step of the recursion.
  double* sin_q = ws.sin_q.data();
  double* cos_q = ws.cos_q.data();
  for (int i = 0; i < n; ++i) sin_cos(q[i], sin_q[i], cos_q[i]);
  for (int i = 0; i < n; ++i) {
    const Body& body = model.body(i);
    BodyState& s = ws.bodies[static_cast<std::size_t>(i)];
    const BodyState& p = body.parent >= 0 ? ws.bodies[static_cast<std::size_t>(body.parent)] : base;
    const Eigen::Matrix3d& rotation_p = p.rotation;
    const Eigen::Vector3d &origin_p = p.origin_m, &omega_p = p.omega_radps, &velocity_p = p.velocity_mps,
                          &alpha_p = p.alpha_bias, &accel_p = p.accel_bias;
    const JointKinematics& joint = ws.joints[static_cast<std::size_t>(i)];
    s.axis = rotation_p * joint.axis_in_parent;  // the joint motion leaves its own axis fixed
    Eigen::Vector3d r = rotation_p * body.origin_in_parent_m;
    const Eigen::Vector3d zqd = s.axis * qd[i];
    if (body.type == JointType::kRevolute) {
      const Eigen::Matrix3d in_parent =
          joint.rotation_in_parent + sin_q[i] * joint.rotation_k + (1.0 - cos_q[i]) * joint.rotation_k2;
      s.rotation.noalias() = rotation_p * in_parent;
    } else {
      s.rotation.noalias() = rotation_p * joint.rotation_in_parent;
      r += s.axis * q[i];
    }
    s.origin_m = origin_p + r;
    const Eigen::Vector3d omega_r = omega_p.cross(r);
    s.velocity_mps = velocity_p + omega_r;
    s.accel_bias = accel_p + alpha_p.cross(r) + omega_p.cross(omega_r);
    if (body.type == JointType::kRevolute) {
      s.omega_radps = omega_p + zqd;
      s.alpha_bias = alpha_p + omega_p.cross(zqd);
    } else {
      s.omega_radps = omega_p;
      s.velocity_mps += zqd;
      s.alpha_bias = alpha_p;
      s.accel_bias += 2.0 * omega_p.cross(zqd);
    }
    s.com_m = s.origin_m + s.rotation * body.mass.com_m;
  }
}

}  // namespace

SAFEPRIO_KERNEL void forward_kinematics(const RobotModel& model, DynamicsWorkspace& ws, const Eigen::VectorXd& q,
                                        const Eigen::VectorXd& qd) {
  ws.q = q;
  ws.qd = qd;
  ws.base_pose = model.base_pose();
  // The fixed base as the parent of the root bodies: at rest, at its pose.
  BodyState& base = ws.fixed_base;
  base.rotation = model.base_pose().rotation;
  base.origin_m = model.base_pose().translation_m;
  forward_kinematics_pass(model, ws, base, q, qd);
}

SAFEPRIO_KERNEL void forward_kinematics_floating(const RobotModel& model, DynamicsWorkspace& ws,
                                                 const BaseState& base_state, const Eigen::VectorXd& q,
                                                 const Eigen::VectorXd& qd) {
  ws.q = q;
  ws.qd = qd;
  ws.base_pose = base_state.pose;
  BodyState& base = ws.base;
  base.rotation = base_state.pose.rotation;
  base.origin_m = base_state.pose.translation_m;
  base.velocity_mps = base_state.velocity_mps;
  base.omega_radps = base_state.omega_radps;
  base.accel_bias.setZero();  // the base's acceleration is a coordinate of ν̇
  base.alpha_bias.setZero();
  base.com_m = base.origin_m + base.rotation * model.base_mass().com_m;
  forward_kinematics_pass(model, ws, base, q, qd);
}

namespace {

// Composite inertias of every subtree, as spatial inertias about the world
// origin so that combining them is a plain sum.
void composite_inertias(const RobotModel& model, DynamicsWorkspace& ws) {
  const int n = model.dof();
  auto& bodies = ws.bodies;
  for (int i = 0; i < n; ++i) {
    BodyState& s = bodies[static_cast<std::size_t>(i)];
    const double m = model.body(i).mass.mass_kg;
    s.composite_mass = m;
    s.composite_first_moment = m * s.com_m;
    s.composite_inertia_origin =
        s.rotation * model.body(i).mass.inertia_kgm2 * s.rotation.transpose() + point_mass_inertia(m, s.com_m);
  }
  for (int i = n - 1; i >= 0; --i) {
    const int parent = model.body(i).parent;
    if (parent < 0) continue;
    const BodyState& s = bodies[static_cast<std::size_t>(i)];
    BodyState& p = bodies[static_cast<std::size_t>(parent)];
    p.composite_mass += s.composite_mass;
    p.composite_first_moment += s.composite_first_moment;
    p.composite_inertia_origin += s.composite_inertia_origin;
  }
}

// The spatial force (force, moment about the world origin) that gives the
// composite body `s` a unit acceleration along a joint at `origin` with
// `axis` (revolute: rotation about it; otherwise translation) from rest.
void unit_motion_force(const BodyState& s, const Eigen::Vector3d& axis, const Eigen::Vector3d& origin, bool revolute,
                       Eigen::Vector3d& force, Eigen::Vector3d& moment_origin) {
  if (revolute) {
    const Eigen::Vector3d accel_origin = origin.cross(axis);
    force = s.composite_mass * accel_origin + axis.cross(s.composite_first_moment);
    moment_origin = s.composite_inertia_origin * axis + s.composite_first_moment.cross(accel_origin);
  } else {
    force = s.composite_mass * axis;
    moment_origin = s.composite_first_moment.cross(axis);
  }
}

// Column i of the joint block (rows and columns from `offset`): the force
// of unit_motion_force projected on every joint that carries subtree i.
void joint_block(const RobotModel& model, const DynamicsWorkspace& ws, Eigen::MatrixXd& mass, int offset,
                 Eigen::Matrix<double, 6, Eigen::Dynamic>* base_rows) {
  const auto& bodies = ws.bodies;
  for (int i = 0; i < model.dof(); ++i) {
    const Body& body = model.body(i);
    const BodyState& s = bodies[static_cast<std::size_t>(i)];
    Eigen::Vector3d force, moment_origin;
    unit_motion_force(s, s.axis, s.origin_m, body.type == JointType::kRevolute, force, moment_origin);
    for (int j = i; j >= 0; j = model.body(j).parent) {
      const BodyState& sj = bodies[static_cast<std::size_t>(j)];
      const double value = model.body(j).type == JointType::kRevolute
                               ? sj.axis.dot(moment_origin - sj.origin_m.cross(force))
                               : sj.axis.dot(force);
      mass(offset + j, offset + i) = value;
      mass(offset + i, offset + j) = value;
    }
    if (base_rows != nullptr) {
      base_rows->col(i).head<3>() = force;
      base_rows->col(i).tail<3>() = moment_origin - ws.base.origin_m.cross(force);
    }
  }
}

}  // namespace

void mass_matrix(const RobotModel& model, DynamicsWorkspace& ws, Eigen::MatrixXd& mass) {
  composite_inertias(model, ws);
  mass.setZero();  // joints on different branches stay uncoupled
  joint_block(model, ws, mass, 0, nullptr);
}

void mass_matrix_floating(const RobotModel& model, DynamicsWorkspace& ws, Eigen::MatrixXd& mass) {
  const int n = model.dof();
  composite_inertias(model, ws);
  mass.setZero();
  joint_block(model, ws, mass, 6, &ws.base_rows);
  mass.block(0, 6, 6, n) = ws.base_rows;
  mass.block(6, 0, n, 6) = ws.base_rows.transpose();
  // The whole robot as one composite body, moved by the base's six unit
  // motions: translations along the world axes, rotations about them
  // through the base origin.
  BodyState& all = ws.base;
  const MassProperties& own = model.base_mass();
  all.composite_mass = own.mass_kg;
  all.composite_first_moment = own.mass_kg * all.com_m;
  all.composite_inertia_origin =
      all.rotation * own.inertia_kgm2 * all.rotation.transpose() + point_mass_inertia(own.mass_kg, all.com_m);
  for (int i = 0; i < n; ++i) {
    if (model.body(i).parent >= 0) continue;
    const BodyState& s = ws.bodies[static_cast<std::size_t>(i)];
    all.composite_mass += s.composite_mass;
    all.composite_first_moment += s.composite_first_moment;
    all.composite_inertia_origin += s.composite_inertia_origin;
  }
  for (int k = 0; k < 6; ++k) {
    Eigen::Vector3d force, moment_origin;
    unit_motion_force(all, Eigen::Vector3d::Unit(k % 3), all.origin_m, k >= 3, force, moment_origin);
    mass.col(k).head<3>() = force;
    mass.col(k).segment<3>(3) = moment_origin - all.origin_m.cross(force);
  }
  for (int k = 1; k < 6; ++k)  // the block is symmetric; rounding of the two triangles is not
    for (int r = 0; r < k; ++r) mass(r, k) = mass(k, r);
}

void bias_forces(const RobotModel& model, DynamicsWorkspace& ws, const Eigen::Vector3d& gravity_mps2,
                 Eigen::VectorXd& bias) {
  newton_euler(model, ws, gravity_mps2, nullptr, bias);
}

void bias_forces_floating(const RobotModel& model, DynamicsWorkspace& ws, const Eigen::Vector3d& gravity_mps2,
                          Eigen::VectorXd& bias) {
  newton_euler_floating(model, ws, gravity_mps2, nullptr, bias);
}

void inverse_dynamics_floating(const RobotModel& model, DynamicsWorkspace& ws, const Eigen::Vector3d& gravity_mps2,
                               const Eigen::VectorXd& nu_dot, Eigen::VectorXd& tau) {
  newton_euler_floating(model, ws, gravity_mps2, &nu_dot, tau);
}

void inverse_dynamics(const RobotModel& model, DynamicsWorkspace& ws, const Eigen::Vector3d& gravity_mps2,
                      const Eigen::VectorXd& qdd, Eigen::VectorXd& tau) {
  newton_euler(model, ws, gravity_mps2, &qdd, tau);
}

Eigen::Vector3d point_position(const DynamicsWorkspace& ws, const BodyPoint& point) {
  if (point.body < 0) return ws.base_pose.apply(point.offset_m);
  const BodyState& s = ws.bodies[static_cast<std::size_t>(point.body)];
  return s.origin_m + s.rotation * point.offset_m;
}

SAFEPRIO_KERNEL void point_kinematics(const RobotModel& model, const DynamicsWorkspace& ws, const BodyPoint& point,
                                      Eigen::Vector3d& position_m, Eigen::Vector3d& velocity_mps,
                                      Eigen::Matrix<double, 3, Eigen::Dynamic>& jacobian,
                                      Eigen::Vector3d& jdot_qdot_mps2) {
  jacobian.setZero();
  if (point.body < 0) {
    position_m = model.base_pose().apply(point.offset_m);
    velocity_mps.setZero();
    jdot_qdot_mps2.setZero();
    return;
  }
  const BodyState& s = ws.bodies[static_cast<std::size_t>(point.body)];
  const Eigen::Vector3d r = s.rotation * point.offset_m;
  position_m = s.origin_m + r;
  const Eigen::Vector3d omega_r = s.omega_radps.cross(r);
  velocity_mps = s.velocity_mps + omega_r;
  jdot_qdot_mps2 = s.accel_bias + s.alpha_bias.cross(r) + s.omega_radps.cross(omega_r);
  for (const int j : model.supports(point.body)) {
    const BodyState& sj = ws.bodies[static_cast<std::size_t>(j)];
    if (model.body(j).type == JointType::kRevolute) {
      jacobian.col(j) = sj.axis.cross(position_m - sj.origin_m);
    } else {
      jacobian.col(j) = sj.axis;
    }
  }
}

void frame_orientation_kinematics(const RobotModel& model, const DynamicsWorkspace& ws, int body,
                                  const Eigen::Matrix3d& in_body, Eigen::Matrix3d& rotation,
                                  Eigen::Vector3d& angular_velocity_radps,
                                  Eigen::Matrix<double, 3, Eigen::Dynamic>& jacobian,
                                  Eigen::Vector3d& jdot_qdot_radps2) {
  jacobian.setZero();
  if (body < 0) {
    rotation.noalias() = model.base_pose().rotation * in_body;
    angular_velocity_radps.setZero();
    jdot_qdot_radps2.setZero();
    return;
  }
  const BodyState& s = ws.bodies[static_cast<std::size_t>(body)];
  rotation.noalias() = s.rotation * in_body;
  angular_velocity_radps = s.omega_radps;
  jdot_qdot_radps2 = s.alpha_bias;  // ω̇ at q̈ = 0
  for (int j = body; j >= 0; j = model.body(j).parent)
    if (model.body(j).type == JointType::kRevolute) jacobian.col(j) = ws.bodies[static_cast<std::size_t>(j)].axis;
}

void center_of_mass_kinematics(const RobotModel& model, const DynamicsWorkspace& ws, Eigen::Vector3d& position_m,
                               Eigen::Vector3d& velocity_mps, Eigen::Matrix<double, 3, Eigen::Dynamic>& jacobian,
                               Eigen::Vector3d& jdot_qdot_mps2) {
  const double base_mass = model.base_mass().mass_kg;
  double total = base_mass;
  position_m = base_mass * model.base_pose().apply(model.base_mass().com_m);
  velocity_mps.setZero();
  jacobian.setZero();
  jdot_qdot_mps2.setZero();
  for (int i = 0; i < model.dof(); ++i) {
    const BodyState& s = ws.bodies[static_cast<std::size_t>(i)];
    const double m = model.body(i).mass.mass_kg;
    if (m == 0.0) continue;
    total += m;
    const Eigen::Vector3d r = s.com_m - s.origin_m;
    const Eigen::Vector3d omega_r = s.omega_radps.cross(r);
    position_m += m * s.com_m;
    velocity_mps += m * (s.velocity_mps + omega_r);
    jdot_qdot_mps2 += m * (s.accel_bias + s.alpha_bias.cross(r) + s.omega_radps.cross(omega_r));
    for (int j = i; j >= 0; j = model.body(j).parent) {
      const BodyState& sj = ws.bodies[static_cast<std::size_t>(j)];
      if (model.body(j).type == JointType::kRevolute) jacobian.col(j) += m * sj.axis.cross(s.com_m - sj.origin_m);
      else jacobian.col(j) += m * sj.axis;
    }
  }
  if (!(total > 0.0)) return;  // a massless model: c = 0, J = 0
  position_m /= total;
  velocity_mps /= total;
  jacobian /= total;
  jdot_qdot_mps2 /= total;
}

double total_energy(const RobotModel& model, const DynamicsWorkspace& ws, const Eigen::Vector3d& gravity_mps2) {
  double energy = 0.0;
  for (int i = 0; i < model.dof(); ++i) {
    const BodyState& s = ws.bodies[static_cast<std::size_t>(i)];
    const Body& body = model.body(i);
    const double m = body.mass.mass_kg;
    const Eigen::Vector3d v_com = s.velocity_mps + s.omega_radps.cross(s.com_m - s.origin_m);
    const Eigen::Vector3d omega_body = s.rotation.transpose() * s.omega_radps;
    energy += 0.5 * m * v_com.squaredNorm() + 0.5 * omega_body.dot(body.mass.inertia_kgm2 * omega_body) -
              m * gravity_mps2.dot(s.com_m);
  }
  return energy;
}

}  // namespace safeprio::engine

namespace safeprio::engine {
namespace {

// [r]×: the matrix with [r]× x = r × x.
Eigen::Matrix3d cross_matrix(const Eigen::Vector3d& r) {
  Eigen::Matrix3d k;
  k << 0.0, -r.z(), r.y(), r.z(), 0.0, -r.x(), -r.y(), r.x(), 0.0;
  return k;
}

}  // namespace

void point_kinematics_floating(const RobotModel& model, DynamicsWorkspace& ws, const BodyPoint& point,
                               Eigen::Vector3d& position_m, Eigen::Vector3d& velocity_mps,
                               Eigen::Matrix<double, 3, Eigen::Dynamic>& jacobian, Eigen::Vector3d& jdot_nu_mps2) {
  const BodyState& base = ws.base;
  if (point.body < 0) {
    const Eigen::Vector3d r = base.rotation * point.offset_m;
    position_m = base.origin_m + r;
    const Eigen::Vector3d omega_r = base.omega_radps.cross(r);
    velocity_mps = base.velocity_mps + omega_r;
    jdot_nu_mps2 = base.omega_radps.cross(omega_r);
    jacobian.setZero();
  } else {
    point_kinematics(model, ws, point, position_m, velocity_mps, ws.point_jacobian, jdot_nu_mps2);
    jacobian.rightCols(model.dof()) = ws.point_jacobian;
  }
  // v = v_b + ω_b × (x − o_b) + Σ J_j q̇_j.
  jacobian.leftCols<3>().setIdentity();
  jacobian.middleCols<3>(3) = -cross_matrix(position_m - base.origin_m);
}

void frame_orientation_kinematics_floating(const RobotModel& model, DynamicsWorkspace& ws, int body,
                                           const Eigen::Matrix3d& in_body, Eigen::Matrix3d& rotation,
                                           Eigen::Vector3d& angular_velocity_radps,
                                           Eigen::Matrix<double, 3, Eigen::Dynamic>& jacobian,
                                           Eigen::Vector3d& jdot_nu_radps2) {
  jacobian.setZero();
  if (body < 0) {
    rotation.noalias() = ws.base.rotation * in_body;
    angular_velocity_radps = ws.base.omega_radps;
    jdot_nu_radps2.setZero();
  } else {
    frame_orientation_kinematics(model, ws, body, in_body, rotation, angular_velocity_radps, ws.point_jacobian,
                                 jdot_nu_radps2);
    jacobian.rightCols(model.dof()) = ws.point_jacobian;
  }
  jacobian.middleCols<3>(3).setIdentity();  // ω = ω_b + Σ z_j q̇_j
}

void center_of_mass_kinematics_floating(const RobotModel& model, DynamicsWorkspace& ws, Eigen::Vector3d& position_m,
                                        Eigen::Vector3d& velocity_mps,
                                        Eigen::Matrix<double, 3, Eigen::Dynamic>& jacobian,
                                        Eigen::Vector3d& jdot_nu_mps2) {
  const BodyState& base = ws.base;
  const MassProperties& own = model.base_mass();
  const double total = model.total_mass_kg();
  // The moving bodies' part from the fixed-base routine (it weighs the base's
  // centre at the model's fixed pose, so the base's own terms are redone here).
  center_of_mass_kinematics(model, ws, position_m, velocity_mps, ws.point_jacobian, jdot_nu_mps2);
  jacobian.setZero();
  if (!(total > 0.0)) return;
  const Eigen::Vector3d r_own = base.com_m - base.origin_m;
  const Eigen::Vector3d omega_r = base.omega_radps.cross(r_own);
  position_m += (own.mass_kg / total) * (base.com_m - model.base_pose().apply(own.com_m));
  velocity_mps += (own.mass_kg / total) * (base.velocity_mps + omega_r);
  jdot_nu_mps2 += (own.mass_kg / total) * base.omega_radps.cross(omega_r);
  jacobian.rightCols(model.dof()) = ws.point_jacobian;
  // Every body moves with the base: ċ = v_b + ω_b × (c − o_b) + J_c q̇.
  jacobian.leftCols<3>().setIdentity();
  jacobian.middleCols<3>(3) = -cross_matrix(position_m - base.origin_m);
}

double total_energy_floating(const RobotModel& model, const DynamicsWorkspace& ws,
                             const Eigen::Vector3d& gravity_mps2) {
  const BodyState& base = ws.base;
  const MassProperties& own = model.base_mass();
  const Eigen::Vector3d v_com = base.velocity_mps + base.omega_radps.cross(base.com_m - base.origin_m);
  const Eigen::Vector3d omega_body = base.rotation.transpose() * base.omega_radps;
  return total_energy(model, ws, gravity_mps2) + 0.5 * own.mass_kg * v_com.squaredNorm() +
         0.5 * omega_body.dot(own.inertia_kgm2 * omega_body) - own.mass_kg * gravity_mps2.dot(base.com_m);
}

void momentum_floating(const RobotModel& model, const DynamicsWorkspace& ws, Eigen::Vector3d& linear_Ns,
                       Eigen::Vector3d& angular_Nms) {
  // p = Σ m v_c; L about the world origin = Σ (c × m v_c + R I Rᵀ ω).
  auto add = [&](const BodyState& s, const MassProperties& mass) {
    const Eigen::Vector3d v_com = s.velocity_mps + s.omega_radps.cross(s.com_m - s.origin_m);
    linear_Ns += mass.mass_kg * v_com;
    angular_Nms += mass.mass_kg * s.com_m.cross(v_com) +
                   s.rotation * (mass.inertia_kgm2 * (s.rotation.transpose() * s.omega_radps));
  };
  linear_Ns.setZero();
  angular_Nms.setZero();
  add(ws.base, model.base_mass());
  for (int i = 0; i < model.dof(); ++i) add(ws.bodies[static_cast<std::size_t>(i)], model.body(i).mass);
}

}  // namespace safeprio::engine
