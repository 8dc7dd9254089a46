#include "safeprio/engine/sim/sim_world.hpp"

// GroundShape derives btBoxShape, so its inline virtual functions are
// compiled here, where GCC's -Wmaybe-uninitialized flags a btVector4 in
// Bullet's own btBoxShape::getPlane.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>
#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>
#include <BulletCollision/CollisionDispatch/btDefaultCollisionConfiguration.h>
#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <BulletCollision/CollisionShapes/btConvexShape.h>
#include <BulletCollision/NarrowPhaseCollision/btPersistentManifold.h>
#include <BulletCollision/CollisionShapes/btStaticPlaneShape.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "bullet_convert.hpp"

namespace safeprio::engine {
namespace {

// The ground slab: a box whose bounding box reaches `reach_m` above its top
// face. A sole is a box in a compound shape on its link, and Bullet's
// compound algorithm frees a child's collision algorithm, and with it the
// child's contact manifold, in the step its bounding box stops overlapping
// the other object's (btCompoundCollisionAlgorithm::processCollision). With
// exact boxes (margin 0) that is the step a sole's four corners are all above
// the ground, by however little: a loaded sole lost every contact point for
// a step when its corners rose by nanometres (docs/ENGINE.md "Floating base",
// "Why a pushed sole lost its contact"). The reach is the soles' contact
// breaking threshold, the separation up to which a manifold keeps its points
// (btPersistentManifold): a sole's manifold now lives as long as its points
// may, and a point above the ground acts as Bullet's speculative contact (it
// pushes only if the gap would close within the step).
class GroundShape final : public btBoxShape {
 public:
  explicit GroundShape(const btVector3& half_extents) : btBoxShape(half_extents) {}
  void getAabb(const btTransform& t, btVector3& aabb_min, btVector3& aabb_max) const override {
    btBoxShape::getAabb(t, aabb_min, aabb_max);
    aabb_max.setZ(aabb_max.z() + reach_m);  // the slab is never turned: its top face is world +z
  }
  btScalar reach_m = 0.0;
};

// How far above the ground a sole's contact points persist: its manifold's
// contact breaking threshold (the dispatcher takes the smaller of the two
// shapes'; the 100 m slab's is far larger).
btScalar sole_reach(const btCompoundShape& sole) { return sole.getContactBreakingThreshold(gContactBreakingThreshold); }

// Bullet wants each link frame at its centre of mass with principal axes.
struct PrincipalFrame {
  Pose in_body;               // COM frame in the body frame
  Eigen::Vector3d moments;    // principal moments of inertia (kg m²)
};

PrincipalFrame principal_frame(const MassProperties& mass) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(mass.inertia_kgm2);
  PrincipalFrame out;
  out.in_body.rotation = solver.eigenvectors();
  if (out.in_body.rotation.determinant() < 0.0) out.in_body.rotation.col(2) *= -1.0;
  out.in_body.translation_m = mass.com_m;
  out.moments = solver.eigenvalues().cwiseMax(0.0);
  return out;
}

btQuaternion to_bt_quaternion(const Eigen::Matrix3d& rotation) {
  btQuaternion q;
  to_bt(rotation).getRotation(q);
  return q;
}

struct ShapeOnBody {
  std::unique_ptr<btConvexShape> shape;
  Pose in_body;
  PolytopeAxes axes;  // separating-axis candidates (empty: no polytope)
};

// The contact solver's result depends on the order of the dispatcher's
// manifolds, and that order on the world's history: a pair whose manifold
// Bullet released (a sole that left the ground) gets a new one at the end.
// Sorting them by their two collision objects' places in the world before
// every step makes the order a function of which pairs touch, so a reset
// world steps bit for bit as a new one (no allocation: insertion sort of a
// few pointers).
class CanonicalContactsWorld : public btMultiBodyDynamicsWorld {
 public:
  using btMultiBodyDynamicsWorld::btMultiBodyDynamicsWorld;

  void calculateSimulationIslands() override {
    btDispatcher& dispatcher = *getDispatcher();
    const int n = dispatcher.getNumManifolds();
    btPersistentManifold** manifolds = dispatcher.getInternalManifoldPointer();
    auto key = [](const btPersistentManifold* m) {
      const int a = m->getBody0()->getWorldArrayIndex(), b = m->getBody1()->getWorldArrayIndex();
      return std::pair<int, int>(std::min(a, b), std::max(a, b));
    };
    for (int i = 1; i < n; ++i)
      for (int j = i; j > 0 && key(manifolds[j]) < key(manifolds[j - 1]); --j) std::swap(manifolds[j], manifolds[j - 1]);
    for (int i = 0; i < n; ++i) manifolds[i]->m_index1a = i;  // where releaseManifold looks for it
    btMultiBodyDynamicsWorld::calculateSimulationIslands();
  }
};

}  // namespace

struct SimWorld::BulletWorld {
  btDefaultCollisionConfiguration configuration;
  btCollisionDispatcher dispatcher{&configuration};
  btDbvtBroadphase broadphase;
  btMultiBodyConstraintSolver solver;
  CanonicalContactsWorld world{&dispatcher, &broadphase, &solver, &configuration};
  std::unique_ptr<btMultiBody> body;
  // Direct step: the weights the world applies each step (m g, N), and the
  // articulated-body algorithm's scratch, reserved once so no step allocates.
  btVector3 base_weight_N;
  btAlignedObjectArray<btVector3> link_weights_N;
  btAlignedObjectArray<btScalar> scratch_r;
  btAlignedObjectArray<btVector3> scratch_v;
  btAlignedObjectArray<btMatrix3x3> scratch_m;
  std::vector<PrincipalFrame> link_frames;
  // Distance-query shapes: index 0 is the base, index i + 1 body i.
  std::vector<std::vector<ShapeOnBody>> body_shapes;
  std::vector<std::unique_ptr<btConvexShape>> obstacle_shapes;  // per obstacle; nullptr for planes
  std::vector<PolytopeAxes> obstacle_axes;                       // per obstacle (boxes: their faces)
  std::vector<std::unique_ptr<btCollisionShape>> obstacle_world_shapes;
  std::vector<std::unique_ptr<btCollisionObject>> obstacle_objects;
  // Floating base: the root link's COM frame (Bullet's base frame), the
  // ground and the feet's colliders, and the scratch of the collider update.
  PrincipalFrame base_frame;
  std::unique_ptr<GroundShape> ground_shape;
  std::unique_ptr<btCollisionObject> ground;
  std::vector<std::unique_ptr<btBoxShape>> foot_boxes;
  std::vector<std::unique_ptr<btCompoundShape>> foot_shapes;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> foot_colliders;
  btAlignedObjectArray<btQuaternion> scratch_q;
  btAlignedObjectArray<btVector3> scratch_x;

  ~BulletWorld() {
    for (auto& object : obstacle_objects) world.removeCollisionObject(object.get());
    for (auto& collider : foot_colliders) world.removeCollisionObject(collider.get());
    if (ground) world.removeCollisionObject(ground.get());
    if (body) world.removeMultiBody(body.get());
  }
};

SimWorld::SimWorld(const RobotModel& model, const WorldOptions& options) : SimWorld(model, model, options) {}

SimWorld::SimWorld(const RobotModel& model, const RobotModel& plant, const WorldOptions& options)
    : model_(model),
      options_(options),
      bullet_(std::make_unique<BulletWorld>()),
      workspace_(model),
      q_(Eigen::VectorXd::Zero(model.dof())),
      qd_(Eigen::VectorXd::Zero(model.dof())),
      foot_linear_(3, 6 + model.dof()),
      foot_angular_(3, 6 + model.dof()) {
  if (!(options.dt_s > 0.0)) throw std::invalid_argument("world options: dt_s must be positive");
  const int n = model.dof();
  if (plant.dof() != n) throw std::invalid_argument("SimWorld: the plant and the model have different joint counts");
  for (int i = 0; i < n; ++i)
    if (plant.body(i).parent != model.body(i).parent || plant.body(i).type != model.body(i).type)
      throw std::invalid_argument("SimWorld: the plant's tree differs from the model's at joint " +
                                  model.body(i).joint_name);
  for (const Eigen::VectorXd* v : {&options.joint_damping_Nms, &options.joint_friction_Nm}) {
    if (v->size() != 0 && v->size() != n)
      throw std::invalid_argument("world options: plant friction vectors must be empty or have dim dof");
    if (v->size() != 0 && !((v->array() >= 0.0).all())) throw std::invalid_argument("world options: plant friction must be >= 0");
  }
  if (options.joint_friction_Nm.size() != 0 && !(options.friction_velocity_radps > 0.0))
    throw std::invalid_argument("world options: friction_velocity_radps must be positive");
  plant_friction_ = options.joint_damping_Nms.size() != 0 || options.joint_friction_Nm.size() != 0;
  BulletWorld& b = *bullet_;
  const MassProperties& base = plant.base_mass();
  if (options.floating_base) {
    // Bullet's base frame is the root link's COM frame with principal axes,
    // its velocity the COM's (converted in read_state_from_bullet).
    if (!(base.mass_kg > 0.0))
      throw std::invalid_argument("SimWorld: a floating base needs a root link with mass (model '" + plant.name() +
                                  "')");
    options_.use_world_pipeline = true;
    b.base_frame = principal_frame(base);
    b.body = std::make_unique<btMultiBody>(n, base.mass_kg, to_bt(b.base_frame.moments), false, false);
  } else {
    // A fixed base's mass never enters the dynamics; Bullet only needs it positive.
    b.body = std::make_unique<btMultiBody>(n, base.mass_kg > 0.0 ? base.mass_kg : 1.0, btVector3(1, 1, 1), true, false);
    b.body->setBaseWorldTransform(to_bt(model.base_pose()));  // gravity stays along the world's axes
  }
  base_.pose = model.base_pose();
  b.link_frames.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const Body& body = plant.body(i);
    const PrincipalFrame frame = principal_frame(body.mass);
    b.link_frames.push_back(frame);
    // Parent frame in Bullet: the base frame (the root link's frame when
    // fixed, its COM frame when floating) or the parent's COM frame.
    const Pose parent_com = body.parent >= 0            ? b.link_frames[static_cast<std::size_t>(body.parent)].in_body
                            : options.floating_base ? b.base_frame.in_body
                                                    : Pose{};
    const Eigen::Matrix3d& rc = frame.in_body.rotation;
    const Eigen::Matrix3d parent_to_this = rc.transpose() * body.rotation_in_parent.transpose() * parent_com.rotation;
    const Eigen::Vector3d pivot_in_parent =
        parent_com.rotation.transpose() * (body.origin_in_parent_m - parent_com.translation_m);
    const Eigen::Vector3d com_from_pivot = rc.transpose() * frame.in_body.translation_m;
    const Eigen::Vector3d axis = rc.transpose() * body.axis;
    if (body.type == JointType::kRevolute) {
      b.body->setupRevolute(i, body.mass.mass_kg, to_bt(frame.moments), body.parent, to_bt_quaternion(parent_to_this),
                            to_bt(axis), to_bt(pivot_in_parent), to_bt(com_from_pivot), true);
    } else {
      b.body->setupPrismatic(i, body.mass.mass_kg, to_bt(frame.moments), body.parent,
                             to_bt_quaternion(parent_to_this), to_bt(axis), to_bt(pivot_in_parent),
                             to_bt(com_from_pivot), true);
    }
  }
  b.body->finalizeMultiDof();
  b.body->setLinearDamping(0.0);
  b.body->setAngularDamping(0.0);
  b.body->setMaxCoordinateVelocity(options.max_coordinate_velocity);
  b.body->setHasSelfCollision(false);
  b.body->setUseGyroTerm(true);
  b.body->setCanSleep(false);
  b.world.addMultiBody(b.body.get());
  b.world.setGravity(to_bt(options.gravity_mps2));
  // Friction along both tangent directions (Bullet's default constrains one).
  // Warm starting from the whole previous impulse (Bullet's default: 85 %),
  // and more solver iterations than Bullet's 10, which leave standing feet
  // creeping at about 1e-4 m/s (docs/ENGINE.md "Floating base").
  if (options.floating_base) {
    btContactSolverInfo& solver = b.world.getSolverInfo();
    solver.m_solverMode |= SOLVER_USE_2_FRICTION_DIRECTIONS;
    solver.m_warmstartingFactor = 1.0;
    solver.m_numIterations = options.contact_iterations;
  }
  prepare_direct_step(b);

  b.body_shapes.resize(static_cast<std::size_t>(n) + 1);
  auto add_shapes = [&](std::size_t slot, const std::vector<CollisionShape>& shapes) {
    for (const auto& shape : shapes)
      b.body_shapes[slot].push_back(ShapeOnBody{make_bullet_shape(shape), shape.pose, polytope_axes(shape)});
  };
  add_shapes(0, model.base_shapes());
  for (int i = 0; i < n; ++i) add_shapes(static_cast<std::size_t>(i) + 1, model.body(i).shapes);
  auto sphere_of = [](const std::vector<CollisionShape>& shapes) {
    const auto [center, radius] = bounding_sphere_of(shapes);
    return BoundingSphere{center, radius};
  };
  spheres_.push_back(sphere_of(model.base_shapes()));
  for (int i = 0; i < n; ++i) spheres_.push_back(sphere_of(model.body(i).shapes));
  auto capsules_of = [](const std::vector<CollisionShape>& shapes) {
    std::vector<Capsule> out;
    for (const auto& shape : shapes) out.push_back(bounding_capsule_of(shape));
    return out;
  };
  capsules_.push_back(capsules_of(model.base_shapes()));
  for (int i = 0; i < n; ++i) capsules_.push_back(capsules_of(model.body(i).shapes));

  reset();
}

SimWorld::~SimWorld() = default;

// The weights are the products btMultiBodyDynamicsWorld::applyGravity forms
// every step (gravity times mass, the same operands, so the same doubles).
// Scratch capacities are the sizes the articulated-body algorithm resizes
// its arrays to (Bullet 3.24: 2 dof + 7 scalars, 8 links + 6 vectors,
// 4 links + 4 matrices).
void SimWorld::prepare_direct_step(BulletWorld& b) {
  const btMultiBody& body = *b.body;
  const btVector3 gravity = b.world.getGravity();
  const int links = body.getNumLinks();
  b.base_weight_N = gravity * body.getBaseMass();
  b.link_weights_N.resize(links);
  for (int j = 0; j < links; ++j) b.link_weights_N[j] = gravity * body.getLinkMass(j);
  b.scratch_r.reserve(2 * body.getNumDofs() + 7);
  b.scratch_v.reserve(8 * links + 6);
  b.scratch_m.reserve(4 * links + 4);
}

// One step of btMultiBodyDynamicsWorld::stepSimulation(dt, 0, dt) for a lone
// multibody without colliders or constraints, reduced to the calls that
// change its joint state, in the world's order (Bullet 3.24):
//   applyGravity                  -> add m g to every link
//   solveExternalForces           -> articulated-body algorithm, q̇ += dt q̈
//                                    (clamped at the max coordinate velocity)
//   solveInternalConstraints      -> apply and clear the constraint Δq̇
//                                    (zero here; kept: it also turns −0 into +0)
//   integrateMultiBodyTransforms  -> q += dt q̇ with the new q̇
//   clearForces                   -> clear link forces and joint torques
// Skipped, with why they leave q and q̇ untouched: predictPositionsMultiDof
// and forwardKinematics only fill the interpolated and cached world
// transforms read by collision detection and debug drawing; collision
// detection, islands and the solver have no colliders, contacts or
// constraints to act on; the split-impulse velocity added and removed around
// the position update is zero; clearConstraintForces clears forces nothing
// ever sets; the sleeping test is off (setCanSleep(false)) and, without
// colliders, the world never sees the body as asleep anyway.
void SimWorld::step_multibody_directly() {
  BulletWorld& b = *bullet_;
  btMultiBody& body = *b.body;
  const double dt_s = options_.dt_s;
  body.addBaseForce(b.base_weight_N);
  for (int j = 0; j < body.getNumLinks(); ++j) body.addLinkForce(j, b.link_weights_N[j]);
  body.computeAccelerationsArticulatedBodyAlgorithmMultiDof(dt_s, b.scratch_r, b.scratch_v, b.scratch_m,
                                                            /*isConstraintPass=*/false,
                                                            /*jointFeedbackInWorldSpace=*/false,
                                                            /*jointFeedbackInJointFrame=*/false);
  body.processDeltaVeeMultiDof2();
  body.stepPositionsMultiDof(dt_s);
  body.clearForcesAndTorques();
}

int SimWorld::add_obstacle(const Obstacle& obstacle) {
  BulletWorld& b = *bullet_;
  obstacles_.push_back(obstacle);
  b.obstacle_shapes.push_back(make_bullet_shape(obstacle));
  b.obstacle_axes.push_back(polytope_axes(obstacle));
  auto object = std::make_unique<btCollisionObject>();
  object->setCollisionFlags(object->getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT);
  std::unique_ptr<btCollisionShape> world_shape;
  if (obstacle.type == ObstacleType::kPlane) {
    world_shape = std::make_unique<btStaticPlaneShape>(to_bt(obstacle.normal), obstacle.offset_m);
    object->setCollisionShape(world_shape.get());
  } else {
    object->setCollisionShape(b.obstacle_shapes.back().get());
    object->setWorldTransform(to_bt(obstacle.pose));
  }
  b.world.addCollisionObject(object.get(), btBroadphaseProxy::StaticFilter,
                             btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
  b.obstacle_world_shapes.push_back(std::move(world_shape));
  b.obstacle_objects.push_back(std::move(object));
  return static_cast<int>(obstacles_.size()) - 1;
}

int SimWorld::add_box(const std::string& name, const Pose& pose, const Eigen::Vector3d& half_extents_m) {
  return add_obstacle(Obstacle::box(name, pose, half_extents_m));
}

int SimWorld::add_sphere(const std::string& name, const Eigen::Vector3d& center_m, double radius_m) {
  return add_obstacle(Obstacle::sphere(name, center_m, radius_m));
}

int SimWorld::add_plane(const std::string& name, const Eigen::Vector3d& normal, double offset_m) {
  return add_obstacle(Obstacle::plane(name, normal, offset_m));
}

int SimWorld::request_frame(const std::string& link_or_point) { return request_frame(model_.point(link_or_point)); }

int SimWorld::request_frame(const BodyPoint& point) {
  if (point.body < -1 || point.body >= dof()) throw std::invalid_argument("request_frame: body index out of range");
  frames_.push_back(point);
  return n_frames() - 1;
}

int SimWorld::request_orientation(const std::string& link) {
  const LinkFrame& frame = model_.links()[static_cast<std::size_t>(model_.link_index(link))];
  orientations_.push_back(OrientationFrame{frame.body, frame.in_body.rotation});
  return n_orientations() - 1;
}

int SimWorld::add_check_point(const std::string& link_or_point, double radius_m) {
  return add_check_point(model_.point(link_or_point), radius_m);
}

int SimWorld::add_check_point(const BodyPoint& point, double radius_m) {
  if (point.body < -1 || point.body >= dof()) throw std::invalid_argument("add_check_point: body index out of range");
  if (!(radius_m >= 0.0)) throw std::invalid_argument("add_check_point: radius must be >= 0");
  check_points_.push_back(CheckPoint{point, radius_m});
  return n_check_points() - 1;
}

void SimWorld::reset(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  set_state(q, qd);
  time_s_ = 0.0;
}

void SimWorld::reset() {
  q_.setZero();
  qd_.setZero();
  reset(q_, qd_);
}

void SimWorld::reset(const BaseState& base, const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  if (!floating_base()) throw std::invalid_argument("reset: a base state needs WorldOptions::floating_base");
  base_ = base;
  reset(q, qd);
}

void SimWorld::set_state(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  if (q.size() != dof() || qd.size() != dof()) throw std::invalid_argument("set_state: q and qd must have dim dof");
  btMultiBody& body = *bullet_->body;
  body.clearForcesAndTorques();
  for (int i = 0; i < dof(); ++i) {
    body.setJointPos(i, q[i]);
    body.setJointVel(i, qd[i]);
  }
  if (floating_base()) write_base_to_bullet();
  read_state_from_bullet();
}

// Bullet's base is the root link's COM frame: pose T_root · T_com, velocity
// of the COM v_b + ω × R c. The colliders follow the new state.
void SimWorld::write_base_to_bullet() {
  BulletWorld& b = *bullet_;
  btMultiBody& body = *b.body;
  body.setBaseWorldTransform(to_bt(base_.pose * b.base_frame.in_body));
  const Eigen::Vector3d r = base_.pose.rotation * b.base_frame.in_body.translation_m;
  body.setBaseVel(to_bt(Eigen::Vector3d(base_.velocity_mps + base_.omega_radps.cross(r))));
  body.setBaseOmega(to_bt(base_.omega_radps));
  body.forwardKinematics(b.scratch_q, b.scratch_x);
  body.updateCollisionObjectWorldTransforms(b.scratch_q, b.scratch_x);
  for (Foot& foot : feet_) foot.wrench = ContactWrench{};
  // Contacts of the old state would warm-start the new one.
  for (int m = 0; m < b.dispatcher.getNumManifolds(); ++m) b.dispatcher.getManifoldByIndexInternal(m)->clearManifold();
}

bool SimWorld::state_finite() const {
  return q_.allFinite() && qd_.allFinite() &&
         (!floating_base() || (base_.pose.rotation.allFinite() && base_.pose.translation_m.allFinite() &&
                               base_.velocity_mps.allFinite() && base_.omega_radps.allFinite()));
}

void SimWorld::step(const Eigen::VectorXd& tau) {
  step_bare(tau);
  if (!feet_.empty()) measure_contacts();
}

void SimWorld::step_bare(const Eigen::VectorXd& tau) {
  btMultiBody& body = *bullet_->body;
  // Bullet clears applied torques after every step.
  if (plant_friction_) {
    const Eigen::VectorXd& d = options_.joint_damping_Nms;
    const Eigen::VectorXd& c = options_.joint_friction_Nm;
    for (int i = 0; i < dof(); ++i) {
      double applied = tau[i];
      if (d.size() != 0) applied -= d[i] * qd_[i];
      if (c.size() != 0) applied -= c[i] * std::tanh(qd_[i] / options_.friction_velocity_radps);
      body.addJointTorque(i, applied);
    }
  } else {
    for (int i = 0; i < dof(); ++i) body.addJointTorque(i, tau[i]);
  }
  if (options_.use_world_pipeline) {
    bullet_->world.stepSimulation(options_.dt_s, 0, options_.dt_s);
  } else {
    step_multibody_directly();
  }
  time_s_ += options_.dt_s;
  read_state_from_bullet();
}

void SimWorld::read_state_from_bullet() {
  const btMultiBody& body = *bullet_->body;
  for (int i = 0; i < dof(); ++i) {
    q_[i] = body.getJointPos(i);
    qd_[i] = body.getJointVel(i);
  }
  if (floating_base()) {
    const Pose com = Pose{from_bt(btMatrix3x3(body.getWorldToBaseRot().inverse())), from_bt(body.getBasePos())};
    base_.pose = com * bullet_->base_frame.in_body.inverse();
    base_.omega_radps = from_bt(body.getBaseOmega());
    base_.velocity_mps = from_bt(body.getBaseVel()) - base_.omega_radps.cross(com.translation_m - base_.pose.translation_m);
  }
  kinematics_valid_ = false;
}

void SimWorld::ensure_kinematics() {
  if (kinematics_valid_) return;
  if (floating_base()) forward_kinematics_floating(model_, workspace_, base_, q_, qd_);
  else forward_kinematics(model_, workspace_, q_, qd_);
  kinematics_valid_ = true;
}

void SimWorld::add_ground(double friction, double height_m) {
  BulletWorld& b = *bullet_;
  if (!floating_base()) throw std::invalid_argument("add_ground: the ground needs WorldOptions::floating_base");
  if (b.ground) throw std::invalid_argument("add_ground: the world has a ground already");
  if (!(friction >= 0.0) || !std::isfinite(height_m)) throw std::invalid_argument("add_ground: expected friction >= 0");
  // A slab 100 m wide, its top face the ground: box against box, Bullet's
  // box–box detector clips the whole face contact (up to 4 points of a sole)
  // in one step, where a btStaticPlaneShape gives one new point per step.
  b.ground_shape = std::make_unique<GroundShape>(btVector3(50.0, 50.0, 0.5));
  b.ground_shape->setMargin(0.0);
  for (const auto& sole : b.foot_shapes) b.ground_shape->reach_m = std::max(b.ground_shape->reach_m, sole_reach(*sole));
  b.ground = std::make_unique<btCollisionObject>();
  b.ground->setCollisionShape(b.ground_shape.get());
  b.ground->setWorldTransform(btTransform(btMatrix3x3::getIdentity(), btVector3(0.0, 0.0, height_m - 0.5)));
  b.ground->setCollisionFlags(b.ground->getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT);
  // Bullet multiplies the two bodies' coefficients (btManifoldResult): the
  // feet carry 1, so the contact's μ is the ground's.
  b.ground->setFriction(friction);
  b.ground->setRestitution(0.0);
  b.world.addCollisionObject(b.ground.get(), btBroadphaseProxy::StaticFilter,
                             btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
  has_ground_ = true;
  ground_height_m_ = height_m;
}

BaseState SimWorld::seat_on_ground(const Pose& pose, const Eigen::VectorXd& q) {
  if (!has_ground_ || feet_.empty()) throw std::invalid_argument("seat_on_ground: needs a ground and a foot");
  if (q.size() != dof()) throw std::invalid_argument("seat_on_ground: q must have dim dof");
  BaseState base;
  base.pose = pose;
  DynamicsWorkspace ws(model_);
  forward_kinematics_floating(model_, ws, base, q, Eigen::VectorXd::Zero(dof()));
  double lowest = std::numeric_limits<double>::infinity();
  for (const Foot& foot : feet_) {
    const BodyState& s = ws.bodies[static_cast<std::size_t>(foot.frame.body)];
    const Eigen::Matrix3d axes = s.rotation * foot.in_body;
    const Eigen::Vector3d origin = s.origin_m + s.rotation * foot.frame.offset_m;
    for (const double x : {-1.0, 1.0})
      for (const double y : {-1.0, 1.0}) {
        const Eigen::Vector3d corner =
            origin + axes * Eigen::Vector3d(x * foot.half_extents_m.x(), y * foot.half_extents_m.y(), 0.0);
        lowest = std::min(lowest, corner.z());
      }
  }
  base.pose.translation_m.z() += ground_height_m_ - kSeatDepth_m - lowest;
  return base;
}

int SimWorld::add_foot(const std::string& contact_frame, const Eigen::Vector3d& half_extents_m) {
  BulletWorld& b = *bullet_;
  if (!floating_base()) throw std::invalid_argument("add_foot: feet need WorldOptions::floating_base");
  if (!((half_extents_m.array() > 0.0).all()) || !half_extents_m.allFinite())
    throw std::invalid_argument("add_foot: " + contact_frame + ": half extents must be positive");
  const LinkFrame& link = model_.links()[static_cast<std::size_t>(model_.link_index(contact_frame))];
  if (link.body < 0) throw std::invalid_argument("add_foot: " + contact_frame + " is on the base, not on a leg");
  for (const Foot& foot : feet_)
    if (foot.frame.body == link.body) throw std::invalid_argument("add_foot: " + contact_frame + ": that body has a foot");
  const int j = link.body;
  // The box in the body frame: centred half a thickness above the frame.
  const Pose box_in_body = link.in_body * Pose{Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, half_extents_m.z())};
  const Pose box_in_com = b.link_frames[static_cast<std::size_t>(j)].in_body.inverse() * box_in_body;
  auto box = std::make_unique<btBoxShape>(to_bt(half_extents_m));
  box->setMargin(0.0);
  auto compound = std::make_unique<btCompoundShape>();
  compound->addChildShape(to_bt(box_in_com), box.get());
  auto collider = std::make_unique<btMultiBodyLinkCollider>(b.body.get(), j);
  collider->setCollisionShape(compound.get());
  collider->setFriction(1.0);
  collider->setRestitution(0.0);
  b.world.addCollisionObject(collider.get(), btBroadphaseProxy::DefaultFilter, btBroadphaseProxy::AllFilter);
  b.body->getLink(j).m_collider = collider.get();
  if (b.ground_shape) b.ground_shape->reach_m = std::max(b.ground_shape->reach_m, sole_reach(*compound));
  b.foot_boxes.push_back(std::move(box));
  b.foot_shapes.push_back(std::move(compound));
  b.foot_colliders.push_back(std::move(collider));
  feet_.push_back(Foot{BodyPoint{j, link.in_body.translation_m}, link.in_body.rotation, half_extents_m, ContactWrench{}});
  write_base_to_bullet();  // place the new collider
  return n_feet() - 1;
}

void SimWorld::floating_dynamics(Eigen::MatrixXd& mass, Eigen::VectorXd& bias, Eigen::MatrixXd& contact_jacobian,
                                 Eigen::VectorXd& contact_jdot_nu) {
  const int size = 6 + dof();
  if (!floating_base() || mass.rows() != size || mass.cols() != size || bias.size() != size ||
      contact_jacobian.rows() != 6 * n_feet() || contact_jacobian.cols() != size ||
      contact_jdot_nu.size() != 6 * n_feet())
    throw std::invalid_argument("floating_dynamics: a floating-base world; M (6+n)², h 6+n, J_c 6 feet x (6+n)");
  ensure_kinematics();
  mass_matrix_floating(model_, workspace_, mass);
  bias_forces_floating(model_, workspace_, options_.gravity_mps2, bias);
  Eigen::Vector3d x, v, a;
  Eigen::Matrix3d rotation;
  for (int f = 0; f < n_feet(); ++f) {
    const Foot& foot = feet_[static_cast<std::size_t>(f)];
    point_kinematics_floating(model_, workspace_, foot.frame, x, v, foot_linear_, a);
    contact_jacobian.middleRows<3>(6 * f) = foot_linear_;
    contact_jdot_nu.segment<3>(6 * f) = a;
    frame_orientation_kinematics_floating(model_, workspace_, foot.frame.body, foot.in_body, rotation, v, foot_angular_,
                                          a);
    contact_jacobian.middleRows<3>(6 * f + 3) = foot_angular_;
    contact_jdot_nu.segment<3>(6 * f + 3) = a;
  }
}

// Over the manifolds between a foot's collider and the ground: the normal
// impulse along the point's normal and the two friction impulses along their
// directions, each acting on body A of the manifold (btMultiBodyConstraintSolver);
// the impulses' sum over dt is the force, their moments about the contact
// frame the moment, the normal-force-weighted mean point the CoP.
void SimWorld::measure_contacts() {
  BulletWorld& b = *bullet_;
  ensure_kinematics();
  const double dt = options_.dt_s;
  for (std::size_t f = 0; f < feet_.size(); ++f) {
    Foot& foot = feet_[f];
    ContactWrench& w = foot.wrench;
    w = ContactWrench{};
    const BodyState& s = workspace_.bodies[static_cast<std::size_t>(foot.frame.body)];
    const Eigen::Vector3d origin = s.origin_m + s.rotation * foot.frame.offset_m;
    const Eigen::Matrix3d axes = s.rotation * foot.in_body;
    const btCollisionObject* collider = b.foot_colliders[f].get();
    Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
    double normal_sum = 0.0;
    const int n_manifolds = b.dispatcher.getNumManifolds();
    for (int m = 0; m < n_manifolds; ++m) {
      const btPersistentManifold* manifold = b.dispatcher.getManifoldByIndexInternal(m);
      const bool foot_is_a = manifold->getBody0() == collider && manifold->getBody1() == b.ground.get();
      const bool foot_is_b = manifold->getBody1() == collider && manifold->getBody0() == b.ground.get();
      if (!foot_is_a && !foot_is_b) continue;
      const double sign = foot_is_a ? 1.0 : -1.0;
      for (int k = 0; k < manifold->getNumContacts(); ++k) {
        const btManifoldPoint& pt = manifold->getContactPoint(k);
        const Eigen::Vector3d impulse = from_bt(pt.m_normalWorldOnB * pt.m_appliedImpulse +
                                                pt.m_lateralFrictionDir1 * pt.m_appliedImpulseLateral1 +
                                                pt.m_lateralFrictionDir2 * pt.m_appliedImpulseLateral2);
        if (impulse.isZero(0.0)) continue;
        const Eigen::Vector3d force = sign * impulse / dt;
        const Eigen::Vector3d at = from_bt(foot_is_a ? pt.getPositionWorldOnB() : pt.getPositionWorldOnA());
        w.force_N += force;
        w.moment_Nm += (at - origin).cross(force);
        const double fn = sign * pt.m_appliedImpulse / dt;
        weighted += fn * at;
        normal_sum += fn;
        ++w.points;
      }
    }
    const Eigen::Vector3d local = axes.transpose() * w.force_N;
    w.normal_N = local.z();
    w.tangential_N = local.head<2>().norm();
    if (normal_sum != 0.0) {
      w.cop_world_m = weighted / normal_sum;
      w.cop_m = (axes.transpose() * (w.cop_world_m - origin)).head<2>();
    }
  }
}

Pose SimWorld::foot_pose(int foot) {
  const Foot& f = feet_.at(static_cast<std::size_t>(foot));
  ensure_kinematics();
  const BodyState& s = workspace_.bodies[static_cast<std::size_t>(f.frame.body)];
  return Pose{s.rotation * f.in_body, s.origin_m + s.rotation * f.frame.offset_m};
}

Eigen::Vector3d SimWorld::center_of_mass_m() {
  ensure_kinematics();
  const double total = model_.total_mass_kg();
  if (!(total > 0.0)) return body_pose(-1).translation_m;
  Eigen::Vector3d weighted = model_.base_mass().mass_kg * body_pose(-1).apply(model_.base_mass().com_m);
  for (int b = 0; b < dof(); ++b)
    weighted += model_.body(b).mass.mass_kg * workspace_.bodies[static_cast<std::size_t>(b)].com_m;
  return weighted / total;
}

void SimWorld::apply_external_force(int body, const Eigen::Vector3d& force_N, const Eigen::Vector3d& point_m) {
  if (body < -1 || body >= dof() || !force_N.allFinite() || !point_m.allFinite())
    throw std::invalid_argument("apply_external_force: body index out of range or a non-finite force or point");
  btMultiBody& multibody = *bullet_->body;
  // Bullet's base and link frames sit at the simulated bodies' centres of mass.
  const btVector3 com = body < 0 ? multibody.getBasePos() : multibody.localPosToWorld(body, btVector3(0, 0, 0));
  const btVector3 moment = to_bt(Eigen::Vector3d(point_m - from_bt(com))).cross(to_bt(force_N));
  if (body < 0) {
    multibody.addBaseForce(to_bt(force_N));
    multibody.addBaseTorque(moment);
  } else {
    multibody.addLinkForce(body, to_bt(force_N));
    multibody.addLinkTorque(body, moment);
  }
}

const DynamicsWorkspace& SimWorld::kinematics() {
  ensure_kinematics();
  return workspace_;
}

btMultiBody& SimWorld::bullet_body() { return *bullet_->body; }

control::DynamicsView SimWorld::make_view() const {
  return control::DynamicsView(dof(), n_frames(), n_orientations(), center_of_mass_,
                               floating_base() ? 6 * n_feet() : -1);
}

void SimWorld::update_view(control::DynamicsView& view, const control::ViewRequest& request) {
  if (view.dof() != dof() || view.frames.size() != frames_.size() ||
      view.mass_matrix.rows() != view.velocity_dim() || view.floating_base != floating_base() ||
      view.orientations.size() != orientations_.size() || view.has_center_of_mass != center_of_mass_ ||
      (floating_base() && view.contact_rows() != 6 * n_feet())) {
    throw std::invalid_argument(
        "update_view: the view was not made by make_view() after the last request_frame() or add_foot()");
  }
  if (floating_base()) {
    update_floating_view(view);
    return;
  }
  ensure_kinematics();
  view.time_s = time_s_;
  view.q = q_;
  view.qd = qd_;
  view.dynamics = this;
  if (request.mass_matrix) mass_matrix(model_, workspace_, view.mass_matrix);
  if (request.bias) bias_forces(model_, workspace_, options_.gravity_mps2, view.bias);
  fill_frames(view, request.frame_jacobians);
}

// The requested frames, orientations and centre of mass, with the fixed
// base's n-column or the floating base's (6 + n)-column Jacobians; a fixed
// base's frame k < 64 whose bit of frame_jacobians is clear gets its
// position and velocity only (ViewRequest::frame_jacobians).
void SimWorld::fill_frames(control::DynamicsView& view, std::uint64_t frame_jacobians) {
  const bool floating = floating_base();
  for (std::size_t k = 0; k < frames_.size(); ++k) {
    control::FrameState& f = view.frames[k];
    if (floating)
      point_kinematics_floating(model_, workspace_, frames_[k], f.position_m, f.velocity_mps, f.jacobian,
                                f.jdot_qdot_mps2);
    else if (k < 64 && !(frame_jacobians >> k & 1))
      point_motion(model_, workspace_, frames_[k], f.position_m, f.velocity_mps);
    else
      point_kinematics(model_, workspace_, frames_[k], f.position_m, f.velocity_mps, f.jacobian, f.jdot_qdot_mps2);
  }
  for (std::size_t k = 0; k < orientations_.size(); ++k) {
    control::OrientationState& o = view.orientations[k];
    const OrientationFrame& frame = orientations_[k];
    if (floating)
      frame_orientation_kinematics_floating(model_, workspace_, frame.body, frame.in_body, o.rotation,
                                            o.angular_velocity_radps, o.jacobian, o.jdot_qdot_radps2);
    else
      frame_orientation_kinematics(model_, workspace_, frame.body, frame.in_body, o.rotation, o.angular_velocity_radps,
                                   o.jacobian, o.jdot_qdot_radps2);
  }
  if (!center_of_mass_) return;
  control::FrameState& c = view.center_of_mass;
  if (floating)
    center_of_mass_kinematics_floating(model_, workspace_, c.position_m, c.velocity_mps, c.jacobian, c.jdot_qdot_mps2);
  else
    center_of_mass_kinematics(model_, workspace_, c.position_m, c.velocity_mps, c.jacobian, c.jdot_qdot_mps2);
}

// Everything a floating-base controller reads: the base state, M and h
// (always: the contact-consistent torque needs both), every frame with its
// 3 × (6 + n) Jacobian, and the feet's contact rows. No InverseDynamics:
// the fixed-base shortcut does not apply.
void SimWorld::update_floating_view(control::DynamicsView& view) {
  floating_dynamics(view.mass_matrix, view.bias, view.contact_jacobian, view.contact_jdot_nu);
  view.time_s = time_s_;
  view.q = q_;
  view.qd = qd_;
  view.dynamics = nullptr;
  view.base_rotation = base_.pose.rotation;
  view.base_position_m = base_.pose.translation_m;
  view.base_velocity_mps = base_.velocity_mps;
  view.base_omega_radps = base_.omega_radps;
  fill_frames(view);
}

void SimWorld::inverse_dynamics(const Eigen::VectorXd& qdd, Eigen::VectorXd& tau) {
  ensure_kinematics();
  engine::inverse_dynamics(model_, workspace_, options_.gravity_mps2, qdd, tau);
}

void SimWorld::check_point_distances(Eigen::Ref<Eigen::MatrixXd> out) {
  if (out.rows() != n_check_points() || out.cols() != static_cast<Eigen::Index>(obstacles_.size())) {
    throw std::invalid_argument("check_point_distances: out must be n_check_points() x obstacles().size()");
  }
  ensure_kinematics();
  for (int c = 0; c < n_check_points(); ++c) {
    const CheckPoint& cp = check_points_[static_cast<std::size_t>(c)];
    const Eigen::Vector3d center = point_position(workspace_, cp.point);
    for (std::size_t o = 0; o < obstacles_.size(); ++o) {
      out(c, static_cast<Eigen::Index>(o)) = signed_distance(obstacles_[o], center) - cp.radius_m;
    }
  }
}

DistanceResult SimWorld::check_point_distance(int check_point, int obstacle) {
  ensure_kinematics();
  const CheckPoint& cp = check_points_.at(static_cast<std::size_t>(check_point));
  return sphere_distance(point_position(workspace_, cp.point), cp.radius_m,
                         obstacles_.at(static_cast<std::size_t>(obstacle)));
}

Pose SimWorld::body_pose(int body) const {
  if (body < 0) return floating_base() ? workspace_.base_pose : model_.base_pose();
  const BodyState& state = workspace_.bodies[static_cast<std::size_t>(body)];
  return Pose{state.rotation, state.origin_m};
}

DistanceResult SimWorld::body_distance(int body, int obstacle) {
  if (body < -1 || body >= dof()) throw std::invalid_argument("body_distance: body index out of range");
  ensure_kinematics();
  const Obstacle& o = obstacles_.at(static_cast<std::size_t>(obstacle));
  const btConvexShape* obstacle_shape = bullet_->obstacle_shapes[static_cast<std::size_t>(obstacle)].get();
  const Pose pose = body_pose(body);
  DistanceResult best;
  best.distance_m = std::numeric_limits<double>::infinity();
  for (const auto& shape : bullet_->body_shapes[static_cast<std::size_t>(body + 1)]) {
    const DistanceResult d = convex_distance(*shape.shape, pose * shape.in_body, o, obstacle_shape, &shape.axes,
                                             &bullet_->obstacle_axes[static_cast<std::size_t>(obstacle)]);
    if (d.distance_m < best.distance_m) best = d;
  }
  return best;
}

const SimWorld::BoundingSphere& SimWorld::bounding_sphere(int body) const {
  if (body < -1 || body >= dof()) throw std::invalid_argument("bounding_sphere: body index out of range");
  return spheres_[static_cast<std::size_t>(body + 1)];
}

int SimWorld::add_link_check(int body) {
  if (body < 0 || body >= dof()) throw std::invalid_argument("add_link_check: body index out of range");
  if (bounding_sphere(body).radius_m < 0.0)
    throw std::invalid_argument("add_link_check: body '" + model_.body(body).link_name + "' has no collision shapes");
  link_checks_.push_back(body);
  return n_link_checks() - 1;
}

int SimWorld::add_self_pair(int body_a, int body_b) {
  for (const int body : {body_a, body_b}) {
    if (body < -1 || body >= dof()) throw std::invalid_argument("add_self_pair: body index out of range");
    if (bounding_sphere(body).radius_m < 0.0) throw std::invalid_argument("add_self_pair: a body without collision shapes");
  }
  if (body_a == body_b) throw std::invalid_argument("add_self_pair: a body paired with itself");
  self_pairs_.emplace_back(body_a, body_b);
  return n_self_pairs() - 1;
}

// The distance from the body's bounding sphere to the obstacle: a lower
// bound of the signed distance of the shapes inside it (for penetration too:
// a subset of the sphere penetrates no deeper than the sphere).
double SimWorld::sphere_bound(int body, const Obstacle& obstacle) const {
  const BoundingSphere& sphere = spheres_[static_cast<std::size_t>(body + 1)];
  return signed_distance(obstacle, body_pose(body).apply(sphere.center_m)) - sphere.radius_m;
}

// A lower bound of the signed distance of a capsule to an obstacle. The
// obstacle's signed distance s is 1-Lipschitz, so on a piece of the segment
// of length ℓ between points where it is s0 and s1 it is at least
// (s0 + s1 − ℓ) / 2; four pieces, minus the radius and the margin of
// capsule_bound.
double SimWorld::capsule_obstacle_bound(const Capsule& capsule, const Pose& pose, const Obstacle& obstacle) const {
  constexpr int kPieces = 4;
  const Eigen::Vector3d a = pose.apply(capsule.a_m), b = pose.apply(capsule.b_m);
  const double piece = (b - a).norm() / kPieces;
  double bound = std::numeric_limits<double>::infinity();
  double previous = signed_distance(obstacle, a);
  for (int k = 1; k <= kPieces; ++k) {
    const double next = signed_distance(obstacle, a + (static_cast<double>(k) / kPieces) * (b - a));
    bound = std::min(bound, 0.5 * (previous + next - piece));
    previous = next;
  }
  const double d = bound - capsule.radius_m;
  return d - 1e-9 - 1e-6 * std::abs(d);
}

void SimWorld::link_distances(Eigen::Ref<Eigen::MatrixXd> out, const Eigen::MatrixXd* skip_from) {
  const auto n_obstacles = static_cast<Eigen::Index>(obstacles_.size());
  if (out.rows() != n_link_checks() || out.cols() != n_obstacles ||
      (skip_from && (skip_from->rows() != out.rows() || skip_from->cols() != out.cols())))
    throw std::invalid_argument("link_distances: out (and skip_from) must be n_link_checks() x obstacles().size()");
  ensure_kinematics();
  for (Eigen::Index l = 0; l < out.rows(); ++l) {
    const int body = link_checks_[static_cast<std::size_t>(l)];
    const auto slot = static_cast<std::size_t>(body + 1);
    for (Eigen::Index o = 0; o < n_obstacles; ++o) {
      const Obstacle& obstacle = obstacles_[static_cast<std::size_t>(o)];
      if (!skip_from) {
        out(l, o) = body_distance(body, static_cast<int>(o)).distance_m;
        ++measured_pairs_;
        continue;
      }
      const double skip = (*skip_from)(l, o);
      const double bound = sphere_bound(body, obstacle);
      if (bound >= skip) {
        out(l, o) = bound;
        ++culled_pairs_;
        continue;
      }
      // Shape by shape: a shape whose capsule bound is ≥ skip is not
      // measured and enters the minimum with its bound. When the shapes'
      // distance is < skip, the closest shape's bound is too, so it is
      // measured and the minimum is exact; otherwise it is a lower bound ≥ skip.
      const Pose pose = body_pose(body);
      double value = std::numeric_limits<double>::infinity();
      bool measured = false;
      const auto& shapes = bullet_->body_shapes[slot];
      for (std::size_t k = 0; k < shapes.size(); ++k) {
        const double shape_bound = capsule_obstacle_bound(capsules_[slot][k], pose, obstacle);
        if (shape_bound >= skip) {
          value = std::min(value, shape_bound);
          continue;
        }
        const ShapeOnBody& shape = shapes[k];
        value = std::min(value, convex_distance(*shape.shape, pose * shape.in_body, obstacle,
                                                bullet_->obstacle_shapes[static_cast<std::size_t>(o)].get(), &shape.axes,
                                                &bullet_->obstacle_axes[static_cast<std::size_t>(o)])
                                    .distance_m);
        measured = true;
      }
      out(l, o) = value;
      ++(measured ? measured_pairs_ : culled_pairs_);
    }
  }
}

DistanceResult SimWorld::body_pair_distance(int body_a, int body_b) {
  if (body_a < -1 || body_a >= dof() || body_b < -1 || body_b >= dof())
    throw std::invalid_argument("body_pair_distance: body index out of range");
  ensure_kinematics();
  const Pose pose_a = body_pose(body_a), pose_b = body_pose(body_b);
  DistanceResult best;
  best.distance_m = std::numeric_limits<double>::infinity();
  for (const auto& a : bullet_->body_shapes[static_cast<std::size_t>(body_a + 1)])
    for (const auto& b : bullet_->body_shapes[static_cast<std::size_t>(body_b + 1)]) {
      const DistanceResult d = pair_distance(*a.shape, pose_a * a.in_body, &a.axes, *b.shape, pose_b * b.in_body, &b.axes);
      if (d.distance_m < best.distance_m) best = d;
    }
  return best;
}

void SimWorld::self_distances(Eigen::Ref<Eigen::VectorXd> out, const Eigen::VectorXd* skip_from) {
  if (out.size() != n_self_pairs() || (skip_from && skip_from->size() != out.size()))
    throw std::invalid_argument("self_distances: out (and skip_from) must have n_self_pairs() values");
  ensure_kinematics();
  for (Eigen::Index p = 0; p < out.size(); ++p) {
    const auto [a, b] = self_pairs_[static_cast<std::size_t>(p)];
    if (!skip_from) {
      out(p) = body_pair_distance(a, b).distance_m;
      ++measured_pairs_;
      continue;
    }
    const double skip = (*skip_from)(p);
    const BoundingSphere& sa = spheres_[static_cast<std::size_t>(a + 1)];
    const BoundingSphere& sb = spheres_[static_cast<std::size_t>(b + 1)];
    const Pose pose_a = body_pose(a), pose_b = body_pose(b);
    const double bound = (pose_a.apply(sa.center_m) - pose_b.apply(sb.center_m)).norm() - sa.radius_m - sb.radius_m;
    if (bound >= skip) {
      out(p) = bound;
      ++culled_pairs_;
      continue;
    }
    // Shape pair by shape pair, with the capsules' bound (as link_distances).
    const auto slot_a = static_cast<std::size_t>(a + 1), slot_b = static_cast<std::size_t>(b + 1);
    const auto& shapes_a = bullet_->body_shapes[slot_a];
    const auto& shapes_b = bullet_->body_shapes[slot_b];
    double value = std::numeric_limits<double>::infinity();
    bool measured = false;
    for (std::size_t i = 0; i < shapes_a.size(); ++i)
      for (std::size_t j = 0; j < shapes_b.size(); ++j) {
        const double pair_bound = capsule_bound(capsules_[slot_a][i], pose_a, capsules_[slot_b][j], pose_b);
        if (pair_bound >= skip) {
          value = std::min(value, pair_bound);
          continue;
        }
        const ShapeOnBody &sa_i = shapes_a[i], &sb_j = shapes_b[j];
        value = std::min(value, pair_distance(*sa_i.shape, pose_a * sa_i.in_body, &sa_i.axes, *sb_j.shape,
                                              pose_b * sb_j.in_body, &sb_j.axes)
                                    .distance_m);
        measured = true;
      }
    out(p) = value;
    ++(measured ? measured_pairs_ : culled_pairs_);
  }
}

}  // namespace safeprio::engine
