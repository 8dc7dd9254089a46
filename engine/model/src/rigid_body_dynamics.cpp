#include "safeprio/engine/model/rigid_body_dynamics.hpp"

#include "safeprio/engine/model/sin_cos.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstring>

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

// The vector kernels: a 3-vector as four doubles (x, y, z, 0), a 3 × 3
// matrix as three such columns (GCC's vector extension; one AVX register
// per vector in the AVX2 clone, two SSE2 registers in the baseline one).
// Lane 3 stays zero. Every sum of three products is formed as
// (p0 + p1) + p2, the same IEEE operations lane by lane in both clones.
// The helpers are inlined into the kernels, so no V4 ever crosses a call:
// GCC's -Wpsabi note (a V4 return value's ABI depends on AVX) does not apply.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
using V4 = double __attribute__((vector_size(32)));

[[gnu::always_inline]] inline V4 get(const Lanes4& l) {
  V4 v;
  std::memcpy(&v, l.v, sizeof v);
  return v;
}
[[gnu::always_inline]] inline void put(Lanes4& l, const V4& v) { std::memcpy(l.v, &v, sizeof v); }
[[gnu::always_inline]] inline V4 of(const Eigen::Vector3d& x) { return V4{x.x(), x.y(), x.z(), 0.0}; }
[[gnu::always_inline]] inline void put3(double* x, const V4& v) {
  x[0] = v[0];
  x[1] = v[1];
  x[2] = v[2];
}
inline Lanes4 lanes(const Eigen::Vector3d& x) { return Lanes4{{x.x(), x.y(), x.z(), 0.0}}; }
[[gnu::always_inline]] inline V4 splat(double s) { return V4{s, s, s, s}; }
template <int I>
[[gnu::always_inline]] inline V4 lane(const V4& v) {
  return __builtin_shufflevector(v, v, I, I, I, I);
}
[[gnu::always_inline]] inline V4 yzx(const V4& a) { return __builtin_shufflevector(a, a, 1, 2, 0, 3); }
[[gnu::always_inline]] inline V4 zxy(const V4& a) { return __builtin_shufflevector(a, a, 2, 0, 1, 3); }
// a × b, the operations of Eigen's cross(): (a_y b_z − a_z b_y, ...)
[[gnu::always_inline]] inline V4 cross(const V4& a, const V4& b) { return yzx(a) * zxy(b) - zxy(a) * yzx(b); }
[[gnu::always_inline]] inline double dot(const V4& a, const V4& b) {
  const V4 p = a * b;
  return (p[0] + p[1]) + p[2];
}
struct M3 {
  V4 c0, c1, c2;
};
[[gnu::always_inline]] inline M3 get(const Lanes4 (&l)[3]) { return M3{get(l[0]), get(l[1]), get(l[2])}; }
[[gnu::always_inline]] inline V4 mul(const M3& m, const V4& v) {
  return (m.c0 * lane<0>(v) + m.c1 * lane<1>(v)) + m.c2 * lane<2>(v);
}
// Mᵀ v, Mᵀ's columns being M's rows.
[[gnu::always_inline]] inline V4 mul_transposed(const M3& m, const V4& v) {
  const V4 zero = {0.0, 0.0, 0.0, 0.0};
  const V4 t0 = __builtin_shufflevector(m.c0, m.c1, 0, 4, 1, 5);  // c0x c1x c0y c1y
  const V4 t1 = __builtin_shufflevector(m.c0, m.c1, 2, 6, 3, 7);  // c0z c1z 0 0
  const V4 t2 = __builtin_shufflevector(m.c2, zero, 0, 4, 1, 5);  // c2x 0 c2y 0
  const V4 t3 = __builtin_shufflevector(m.c2, zero, 2, 6, 3, 7);  // c2z 0 0 0
  const V4 r0 = __builtin_shufflevector(t0, t2, 0, 1, 4, 5);     // row 0
  const V4 r1 = __builtin_shufflevector(t0, t2, 2, 3, 6, 7);     // row 1
  const V4 r2 = __builtin_shufflevector(t1, t3, 0, 1, 4, 5);     // row 2
  return (r0 * lane<0>(v) + r1 * lane<1>(v)) + r2 * lane<2>(v);
}
[[gnu::always_inline]] inline void put(Eigen::Matrix3d& m, const M3& r) {
  put3(m.data(), r.c0);
  put3(m.data() + 3, r.c1);
  put3(m.data() + 6, r.c2);
}
// Column c of the joint's rotation in its parent, R_ip + sin q R_ip K + (1 − cos q) R_ip K².
[[gnu::always_inline]] inline V4 rodrigues_column(const PackedJoint& joint, int c, const V4& sin_q,
                                                  const V4& versine_q) {
  return (get(joint.rotation_in_parent[c]) + sin_q * get(joint.rotation_k[c])) +
         versine_q * get(joint.rotation_k2[c]);
}
// The root bodies' parent (at rest, or the free base) in the packed layout.
inline void pack_base(const BodyState& b, PackedBody& p) {
  for (int k = 0; k < 3; ++k) p.rotation[k] = lanes(b.rotation.col(k));
  p.origin = lanes(b.origin_m);
  p.omega = lanes(b.omega_radps);
  p.velocity = lanes(b.velocity_mps);
  p.alpha_bias = lanes(b.alpha_bias);
  p.accel_bias = lanes(b.accel_bias);
  p.alpha = lanes(b.alpha);
  p.accel = lanes(b.accel);
  p.force = lanes(b.force);
  p.moment = lanes(b.moment);
}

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
  PackedBody& pb = ws.packed_base;
  pack_base(base, pb);
  auto parent_of = [&](int parent) -> PackedBody& {
    return parent >= 0 ? ws.packed[static_cast<std::size_t>(parent)] : pb;
  };
  const V4 zero = {0.0, 0.0, 0.0, 0.0};
  for (int i = 0; i < n; ++i) {
    PackedBody& s = ws.packed[static_cast<std::size_t>(i)];
    if (qdd == nullptr) {
      s.alpha = s.alpha_bias;
      s.accel = s.accel_bias;
    } else {
      const Body& body = model.body(i);
      const V4 qddi = splat((*qdd)[offset + i]);
      const PackedBody& p = parent_of(body.parent);
      // The accelerations are forward_kinematics' velocity-product terms
      // (q̈ = 0) plus what q̈ adds, which propagates without the velocity
      // products: δα = δα_p + z q̈ (revolute), δa = δa_p + δα_p × r (+ z q̈, prismatic).
      const V4 delta_alpha_p = get(p.alpha) - get(p.alpha_bias), delta_accel_p = get(p.accel) - get(p.accel_bias);
      const V4 r = get(s.origin) - get(p.origin);
      V4 accel = (get(s.accel_bias) + delta_accel_p) + cross(delta_alpha_p, r);
      V4 alpha = get(s.alpha_bias) + delta_alpha_p;
      if (body.type == JointType::kRevolute) alpha += get(s.axis) * qddi;
      else accel += get(s.axis) * qddi;
      put(s.alpha, alpha);
      put(s.accel, accel);
    }
    put(s.force, zero);
    put(s.moment, zero);
  }
  const V4 g = of(gravity);
  for (int i = n - 1; i >= 0; --i) {
    const Body& body = model.body(i);
    const PackedJoint& joint = ws.joints[static_cast<std::size_t>(i)];
    PackedBody& s = ws.packed[static_cast<std::size_t>(i)];
    const V4 origin = get(s.origin), omega = get(s.omega), alpha = get(s.alpha);
    const V4 rc = get(s.com) - origin;
    const V4 accel_com = ((get(s.accel) + cross(alpha, rc)) + cross(omega, cross(omega, rc))) - g;
    const V4 f = splat(body.mass.mass_kg) * accel_com;
    const V4 force = get(s.force) + f;
    // I ω̇ + ω × I ω with I = R I_b Rᵀ, evaluated in the body frame (cheaper
    // than forming I): R (I_b ω̇_b + ω_b × I_b ω_b).
    const M3 rotation = get(s.rotation);
    const V4 alpha_body = mul_transposed(rotation, alpha);
    const V4 omega_body = mul_transposed(rotation, omega);
    V4 euler_body;
    if (joint.inertia_is_diagonal) {
      const V4 diagonal = get(joint.inertia_diagonal);
      euler_body = diagonal * alpha_body + cross(omega_body, diagonal * omega_body);
    } else {
      const M3 inertia = get(joint.inertia);
      euler_body = mul(inertia, alpha_body) + cross(omega_body, mul(inertia, omega_body));
    }
    const V4 moment = get(s.moment) + (mul(rotation, euler_body) + cross(rc, f));
    put(s.force, force);
    put(s.moment, moment);
    const V4 axis = get(s.axis);
    tau[offset + i] = body.type == JointType::kRevolute ? dot(axis, moment) : dot(axis, force);
    if (body.parent >= 0 || offset != 0) {
      PackedBody& p = parent_of(body.parent);
      put(p.force, get(p.force) + force);
      put(p.moment, get(p.moment) + (moment + cross(origin - get(p.origin), force)));
    }
  }
  if (offset != 0) {
    put3(base.force.data(), get(pb.force));
    put3(base.moment.data(), get(pb.moment));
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
      packed(static_cast<std::size_t>(model.dof())),
      sin_q(static_cast<std::size_t>(model.dof())),
      cos_q(static_cast<std::size_t>(model.dof())),
      q(Eigen::VectorXd::Zero(model.dof())),
      qd(Eigen::VectorXd::Zero(model.dof())),
      base_rows(6, model.dof()),
      point_jacobian(3, model.dof()) {
  for (int i = 0; i < model.dof(); ++i) {
    const Body& body = model.body(i);
    PackedJoint& j = joints[static_cast<std::size_t>(i)];
    Eigen::Matrix3d k;
    k << 0.0, -body.axis.z(), body.axis.y(), body.axis.z(), 0.0, -body.axis.x(), -body.axis.y(), body.axis.x(), 0.0;
    const Eigen::Matrix3d rotation_k = body.rotation_in_parent * k;
    const Eigen::Matrix3d rotation_k2 = rotation_k * k;
    const Eigen::Matrix3d& inertia = body.mass.inertia_kgm2;
    for (int c = 0; c < 3; ++c) {
      j.rotation_in_parent[c] = lanes(body.rotation_in_parent.col(c));
      j.rotation_k[c] = lanes(rotation_k.col(c));
      j.rotation_k2[c] = lanes(rotation_k2.col(c));
      j.inertia[c] = lanes(inertia.col(c));
    }
    j.axis_in_parent = lanes(body.rotation_in_parent * body.axis);
    j.origin_in_parent = lanes(body.origin_in_parent_m);
    j.com_in_body = lanes(body.mass.com_m);
    j.inertia_diagonal = lanes(inertia.diagonal());
    j.inertia_is_diagonal = inertia(0, 1) == 0.0 && inertia(0, 2) == 0.0 && inertia(1, 0) == 0.0 &&
                            inertia(1, 2) == 0.0 && inertia(2, 0) == 0.0 && inertia(2, 1) == 0.0;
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
  // Four at a time; the last four overlap the previous ones when n is not a
  // multiple of four (an angle computed twice gives the same bits).
  if (n >= 4) {
    for (int i = 0; i < n; i += 4) {
      const int first = std::min(i, n - 4);
      sin_cos_4(q.data() + first, sin_q + first, cos_q + first);
    }
  } else {
    sin_cos_each(q.data(), sin_q, cos_q, n);
  }
  pack_base(base, ws.packed_base);
  for (int i = 0; i < n; ++i) {
    const Body& body = model.body(i);
    const PackedJoint& joint = ws.joints[static_cast<std::size_t>(i)];
    const PackedBody& p = body.parent >= 0 ? ws.packed[static_cast<std::size_t>(body.parent)] : ws.packed_base;
    PackedBody& s = ws.packed[static_cast<std::size_t>(i)];
    const M3 rotation_p = get(p.rotation);
    const V4 origin_p = get(p.origin), omega_p = get(p.omega), velocity_p = get(p.velocity),
             alpha_p = get(p.alpha_bias), accel_p = get(p.accel_bias);
    const V4 axis = mul(rotation_p, get(joint.axis_in_parent));  // the joint motion leaves its own axis fixed
    V4 r = mul(rotation_p, get(joint.origin_in_parent));
    const V4 zqd = axis * splat(qd[i]);
    M3 rotation;
    if (body.type == JointType::kRevolute) {
      const V4 sin_i = splat(sin_q[i]), versine_i = splat(1.0 - cos_q[i]);
      rotation = M3{mul(rotation_p, rodrigues_column(joint, 0, sin_i, versine_i)),
                    mul(rotation_p, rodrigues_column(joint, 1, sin_i, versine_i)),
                    mul(rotation_p, rodrigues_column(joint, 2, sin_i, versine_i))};
    } else {
      const M3 in_parent = get(joint.rotation_in_parent);
      rotation = M3{mul(rotation_p, in_parent.c0), mul(rotation_p, in_parent.c1), mul(rotation_p, in_parent.c2)};
      r += axis * splat(q[i]);
    }
    const V4 origin = origin_p + r;
    const V4 omega_r = cross(omega_p, r);
    V4 velocity = velocity_p + omega_r;
    V4 accel_bias = (accel_p + cross(alpha_p, r)) + cross(omega_p, omega_r);
    V4 omega, alpha_bias;
    if (body.type == JointType::kRevolute) {
      omega = omega_p + zqd;
      alpha_bias = alpha_p + cross(omega_p, zqd);
    } else {
      omega = omega_p;
      velocity += zqd;
      alpha_bias = alpha_p;
      accel_bias += splat(2.0) * cross(omega_p, zqd);
    }
    const V4 com = origin + mul(rotation, get(joint.com_in_body));
    put(s.rotation[0], rotation.c0);
    put(s.rotation[1], rotation.c1);
    put(s.rotation[2], rotation.c2);
    put(s.origin, origin);
    put(s.axis, axis);
    put(s.com, com);
    put(s.omega, omega);
    put(s.velocity, velocity);
    put(s.alpha_bias, alpha_bias);
    put(s.accel_bias, accel_bias);
    BodyState& out = ws.bodies[static_cast<std::size_t>(i)];
    put(out.rotation, rotation);
    put3(out.origin_m.data(), origin);
    put3(out.axis.data(), axis);
    put3(out.com_m.data(), com);
    put3(out.omega_radps.data(), omega);
    put3(out.velocity_mps.data(), velocity);
    put3(out.alpha_bias.data(), alpha_bias);
    put3(out.accel_bias.data(), accel_bias);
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

// point_kinematics' first lines: the same operations, so the same bits.
SAFEPRIO_KERNEL void point_motion(const RobotModel& model, const DynamicsWorkspace& ws, const BodyPoint& point,
                                  Eigen::Vector3d& position_m, Eigen::Vector3d& velocity_mps) {
  if (point.body < 0) {
    position_m = model.base_pose().apply(point.offset_m);
    velocity_mps.setZero();
    return;
  }
  const PackedBody& s = ws.packed[static_cast<std::size_t>(point.body)];
  const V4 r = mul(get(s.rotation), of(point.offset_m));
  const V4 position = get(s.origin) + r, omega = get(s.omega);
  put3(position_m.data(), position);
  put3(velocity_mps.data(), get(s.velocity) + cross(omega, r));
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
  const PackedBody& s = ws.packed[static_cast<std::size_t>(point.body)];
  const V4 r = mul(get(s.rotation), of(point.offset_m));
  const V4 position = get(s.origin) + r, omega = get(s.omega);
  const V4 omega_r = cross(omega, r);
  put3(position_m.data(), position);
  put3(velocity_mps.data(), get(s.velocity) + omega_r);
  put3(jdot_qdot_mps2.data(), (get(s.accel_bias) + cross(get(s.alpha_bias), r)) + cross(omega, omega_r));
  for (const int j : model.supports(point.body)) {
    const PackedBody& sj = ws.packed[static_cast<std::size_t>(j)];
    const V4 column =
        model.body(j).type == JointType::kRevolute ? cross(get(sj.axis), position - get(sj.origin)) : get(sj.axis);
    put3(jacobian.data() + 3 * j, column);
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
