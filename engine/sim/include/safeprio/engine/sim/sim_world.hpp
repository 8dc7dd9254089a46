// One simulated robot among static obstacles: a per-worker Bullet world.
//
// A SimWorld owns its btMultiBodyDynamicsWorld (fixed base, damping 0,
// generalized-velocity clamp raised, self-collision off) built once from a
// shared RobotModel; `reset` rewinds it between rollouts without rebuilding.
// Each `step` applies the given joint torques and advances Bullet by one
// step of its semi-implicit Euler integrator. Obstacles are static collision
// objects for the distance queries; the robot has no Bullet colliders, so no
// contact forces arise (obstacles are constraints of the optimization, as in
// the paper, not physical walls). `update_view` fills the controller's
// DynamicsView from the current Bullet state with the recursive algorithms of
// rigid_body_dynamics.hpp on the same model Bullet simulates (tests check
// they agree: Bullet's q̈ for a torque τ equals M⁻¹(τ − f)), or, for a
// perturbed plant (domain randomization, docs/ROBUSTNESS.md), on the
// controller's nominal model while Bullet simulates the perturbed one. The world is
// also the view's InverseDynamics, so a controller can get M q̈ + f in one
// Newton–Euler pass and ask update_view to skip M and f. No member function
// called per step allocates.
//
// Typical rollout:
//   SimWorld world(model);                       // once per worker
//   world.add_box("wall", pose, half_extents);   // once
//   int ee = world.request_frame("ee");          // once: index into view.frames
//   int cp = world.add_check_point("ee", 0.0);   // once
//   auto view = world.make_view();
//   world.reset(q0, qd0);
//   for (...) { world.update_view(view); tau = controller(view);
//               world.check_point_distances(d); world.step(tau); }
#pragma once

#include "safeprio/control/dynamics_view.hpp"
#include "safeprio/engine/sim/distance.hpp"
#include "safeprio/engine/model/obstacle.hpp"
#include "safeprio/engine/model/rigid_body_dynamics.hpp"
#include "safeprio/engine/model/robot_model.hpp"

#include <Eigen/Core>

#include <memory>
#include <string>
#include <utility>
#include <vector>

class btMultiBody;

namespace safeprio::engine {

struct WorldOptions {
  double dt_s = 1e-3;
  Eigen::Vector3d gravity_mps2 = Eigen::Vector3d(0.0, 0.0, -9.81);
  /// Bullet clamps generalized velocities at this value (its default is 100).
  double max_coordinate_velocity = 1e6;
  /// false: `step` calls btMultiBody's own dynamics and integrator directly,
  /// in the order btMultiBodyDynamicsWorld does (bitwise the same q and q̇,
  /// without the collision and constraint pipeline, which has nothing to do
  /// here; docs/ENGINE.md). true: `step` calls world.stepSimulation(dt, 0, dt).
  bool use_world_pipeline = false;
  /// Joint friction of the simulated plant, which the controller's model
  /// does not know: `step` applies τ_i − d_i q̇_i − c_i tanh(q̇_i / v) with
  /// d = joint_damping_Nms (N m s/rad or N s/m), c = joint_friction_Nm
  /// (Coulomb level, N m or N) and v = friction_velocity_radps (the
  /// smoothing that keeps the explicit integrator stable: the friction's
  /// slope c/v acts as a damping). Each vector is empty (none) or dim dof.
  Eigen::VectorXd joint_damping_Nms;
  Eigen::VectorXd joint_friction_Nm;
  double friction_velocity_radps = 0.05;
  /// A free 6-DOF base (the root link a free body, docs/ENGINE.md "Floating
  /// base") instead of the root bolted at model.base_pose(). Such a world
  /// always steps through the world pipeline (contacts need the solver).
  bool floating_base = false;
  /// Iterations of Bullet's contact solver in a floating-base world (its
  /// default, 10, lets standing feet creep; docs/ENGINE.md "Floating base").
  int contact_iterations = 50;
};

/// What the ground did to one foot during the last step: the sum of the
/// contact solver's impulses over the manifold points between the sole and
/// the ground, divided by dt.
struct ContactWrench {
  Eigen::Vector3d force_N = Eigen::Vector3d::Zero();       ///< world axes
  Eigen::Vector3d moment_Nm = Eigen::Vector3d::Zero();     ///< about the contact frame's origin, world axes
  double normal_N = 0.0;      ///< along the contact frame's z axis
  double tangential_N = 0.0;  ///< ‖force in the contact frame's x–y plane‖
  /// Centre of pressure in the contact frame (x, y; the normal-force-weighted
  /// mean of the contact points); zero when normal_N is 0.
  Eigen::Vector2d cop_m = Eigen::Vector2d::Zero();
  Eigen::Vector3d cop_world_m = Eigen::Vector3d::Zero();
  int points = 0;             ///< manifold points that carried an impulse
};

class SimWorld final : public control::InverseDynamics {
 public:
  /// `model` must outlive the world (workers share one model read-only).
  explicit SimWorld(const RobotModel& model, const WorldOptions& options = {});
  /// A model error: Bullet simulates `plant` (the same tree as `model`, with
  /// other mass properties) while update_view, inverse_dynamics, kinematics
  /// and the distance queries use `model`, the controller's. Both must
  /// outlive the world; throws std::invalid_argument when the trees differ.
  SimWorld(const RobotModel& model, const RobotModel& plant, const WorldOptions& options = {});
  ~SimWorld() override;
  SimWorld(const SimWorld&) = delete;
  SimWorld& operator=(const SimWorld&) = delete;

  const RobotModel& model() const { return model_; }
  const WorldOptions& options() const { return options_; }
  int dof() const { return model_.dof(); }

  // --- Obstacles (static collision objects), added before the rollouts.
  int add_obstacle(const Obstacle& obstacle);
  int add_box(const std::string& name, const Pose& pose, const Eigen::Vector3d& half_extents_m);
  int add_sphere(const std::string& name, const Eigen::Vector3d& center_m, double radius_m);
  int add_plane(const std::string& name, const Eigen::Vector3d& normal, double offset_m);
  const std::vector<Obstacle>& obstacles() const { return obstacles_; }

  // --- Floating base and contacts (WorldOptions::floating_base).
  bool floating_base() const { return options_.floating_base; }
  /// The root link's pose and twist (a fixed base: model.base_pose(), at rest).
  const BaseState& base() const { return base_; }
  /// Time 0, the given base and joint state (floating base only).
  void reset(const BaseState& base, const Eigen::VectorXd& q, const Eigen::VectorXd& qd);
  /// A static ground plane z = height_m with Coulomb friction μ (restitution
  /// 0); a floating-base world only, at most one.
  void add_ground(double friction, double height_m = 0.0);
  /// A foot: a box collider of the given half extents on the body of
  /// `contact_frame`, lying on the frame's x–y plane (the frame at the centre
  /// of the box's lower face, z into the box). Returns its index for
  /// foot_wrench; a floating-base world only.
  int add_foot(const std::string& contact_frame, const Eigen::Vector3d& half_extents_m);
  int n_feet() const { return static_cast<int>(feet_.size()); }
  bool has_ground() const { return has_ground_; }
  double ground_height_m() const { return ground_height_m_; }
  /// How deep seat_on_ground sinks the lowest sole corner into the ground.
  /// Bullet's box–box detector keeps only corners of depth ≥ 0, so soles
  /// placed exactly on the ground lose about half their corners to
  /// round-off on the first step and the robot starts with a jolt
  /// (docs/ENGINE.md "Floating base").
  static constexpr double kSeatDepth_m = 1e-9;
  /// A base at rest with the orientation and x, y of `pose` and the height
  /// that puts the lowest corner of the soles' lower faces (over every foot,
  /// at joint positions q) kSeatDepth_m below the ground. Needs a ground and
  /// at least one foot; setup time (allocates).
  BaseState seat_on_ground(const Pose& pose, const Eigen::VectorXd& q);
  /// The ground's wrench on foot `foot` during the last step.
  const ContactWrench& foot_wrench(int foot) const { return feet_.at(static_cast<std::size_t>(foot)).wrench; }
  /// The sole frame of foot `foot` in the world at the current state (the
  /// centre of its lower face; z into the sole). No allocation.
  Pose foot_pose(int foot);
  /// Half the sole's lengths along its frame's x, y, z (m).
  const Eigen::Vector3d& foot_half_extents(int foot) const {
    return feet_.at(static_cast<std::size_t>(foot)).half_extents_m;
  }
  /// The robot's centre of mass (base and every body) in the world at the
  /// current state (m). No allocation.
  Eigen::Vector3d center_of_mass_m();

  // --- Disturbances.
  /// An external force (world axes, N) on `body` (−1: the base) acting at
  /// the world point `point_m` during the next step only (Bullet clears
  /// applied forces after every step): the force and its moment about the
  /// simulated body's centre of mass are added to Bullet's external loads.
  /// Call it before every step the force should last. No allocation.
  void apply_external_force(int body, const Eigen::Vector3d& force_N, const Eigen::Vector3d& point_m);

  /// Floating base, at the current state: M ((6+n)²), h = RNEA(q, ν, 0)
  /// (6+n), and the feet's contact rows stacked 6 per foot (the contact
  /// frame origin's linear rows, then the foot's angular rows): J_c
  /// (6 n_feet() × (6+n)) and J̇_c ν. Sizes must match; no allocation.
  void floating_dynamics(Eigen::MatrixXd& mass, Eigen::VectorXd& bias, Eigen::MatrixXd& contact_jacobian,
                         Eigen::VectorXd& contact_jdot_nu);

  // --- Task frames: view.frames[i] belongs to the i-th request.
  int request_frame(const std::string& link_or_point);
  int request_frame(const BodyPoint& point);
  int n_frames() const { return static_cast<int>(frames_.size()); }
  /// Orientation frames: view.orientations[i] is the i-th request, the axes
  /// of a link (a named point's own link for points).
  int request_orientation(const std::string& link);
  int n_orientations() const { return static_cast<int>(orientations_.size()); }
  /// Asks every view for the robot's centre of mass (view.center_of_mass).
  void request_center_of_mass() { center_of_mass_ = true; }
  bool center_of_mass_requested() const { return center_of_mass_; }

  // --- Check points: spheres on the robot measured against every obstacle.
  int add_check_point(const std::string& link_or_point, double radius_m = 0.0);
  int add_check_point(const BodyPoint& point, double radius_m = 0.0);
  int n_check_points() const { return static_cast<int>(check_points_.size()); }

  // --- State.
  /// Time 0, the given state, no pending forces.
  void reset(const Eigen::VectorXd& q, const Eigen::VectorXd& qd);
  /// Time 0, q = q̇ = 0.
  void reset();
  /// Overwrites the state without touching the clock.
  void set_state(const Eigen::VectorXd& q, const Eigen::VectorXd& qd);
  const Eigen::VectorXd& q() const { return q_; }
  const Eigen::VectorXd& qd() const { return qd_; }
  double time_s() const { return time_s_; }
  /// False once q or q̇ (or a floating base's pose or twist) holds a NaN or
  /// an infinity (a diverged rollout).
  bool state_finite() const;

  /// Applies τ (dim dof, N m or N; minus the plant's friction, WorldOptions)
  /// during one step of dt_s and advances Bullet.
  void step(const Eigen::VectorXd& tau);
  /// The same step without measuring the feet's contact wrenches
  /// (foot_wrench keeps the previous step's): τ applied, Bullet advanced, q,
  /// q̇ and a floating base's pose and twist read back. The bare Bullet step
  /// the benchmarks compare a control step with (tests/bench).
  void step_bare(const Eigen::VectorXd& tau);

  // --- Dynamics and kinematics of the current state.
  /// A view sized for this world (dof, n_frames(), n_orientations(), centre
  /// of mass; a floating base: its contact rows, 6 per foot).
  control::DynamicsView make_view() const;
  /// Fills q, q̇, every requested frame, orientation and the centre of mass
  /// and, as `request` asks, M and f;
  /// sets view.dynamics to this world. `view` must come from make_view().
  /// A floating base: also the base state, J_c and J̇_c ν of the feet, M and
  /// h always, Jacobians of 6 + dof columns, and no view.dynamics.
  void update_view(control::DynamicsView& view, const control::ViewRequest& request = {});
  /// τ = M(q) q̈ + f(q, q̇) at the current state (one Newton–Euler pass).
  void inverse_dynamics(const Eigen::VectorXd& qdd, Eigen::VectorXd& tau) override;

  // --- Distances at the current state.
  /// out(c, o) = signed distance (m) of check point c to obstacle o; `out`
  /// must be n_check_points() × obstacles().size().
  void check_point_distances(Eigen::Ref<Eigen::MatrixXd> out);
  DistanceResult check_point_distance(int check_point, int obstacle);
  /// Closest approach of a body's collision shapes (body -1: the base) to an
  /// obstacle; +infinity when the body has no shapes.
  DistanceResult body_distance(int body, int obstacle);

  // --- Link geometry (docs/GEOMETRY.md): a body's collision shapes against
  // every obstacle, and pairs of bodies against each other.
  /// A sphere that holds every collision shape of a body, in the body frame
  /// (radius < 0: the body has no shapes). Body -1 is the base.
  struct BoundingSphere {
    Eigen::Vector3d center_m = Eigen::Vector3d::Zero();
    double radius_m = -1.0;
  };
  const BoundingSphere& bounding_sphere(int body) const;
  /// Registers a body (0 … dof−1) with collision shapes for link_distances;
  /// throws std::invalid_argument for a body without shapes.
  int add_link_check(int body);
  int n_link_checks() const { return static_cast<int>(link_checks_.size()); }
  /// Registers a pair of bodies with shapes for self_distances.
  int add_self_pair(int body_a, int body_b);
  int n_self_pairs() const { return static_cast<int>(self_pairs_.size()); }
  /// out(l, o) = signed distance (m) of link check l's shapes to obstacle o
  /// (out: n_link_checks() × obstacles().size()). Culling: with `skip_from`
  /// (same size), a pair whose bounding-sphere lower bound b (sphere
  /// distance ≤ the shapes' signed distance) is ≥ skip_from(l, o) is not
  /// measured and gets out(l, o) = b. nullptr: every pair measured.
  void link_distances(Eigen::Ref<Eigen::MatrixXd> out, const Eigen::MatrixXd* skip_from = nullptr);
  /// out(p) = signed distance between the shapes of self pair p, with the
  /// same culling (sphere-sphere lower bound) as link_distances.
  void self_distances(Eigen::Ref<Eigen::VectorXd> out, const Eigen::VectorXd* skip_from = nullptr);
  /// Closest approach of two bodies' shapes (+infinity when one has none).
  DistanceResult body_pair_distance(int body_a, int body_b);
  /// Pairs measured and pairs skipped by culling since construction.
  long measured_pairs() const { return measured_pairs_; }
  long culled_pairs() const { return culled_pairs_; }

  /// The recursive-algorithm state for the current (q, q̇).
  const DynamicsWorkspace& kinematics();
  /// Bullet's multibody, for cross-checks and benchmarks.
  btMultiBody& bullet_body();

 private:
  struct BulletWorld;
  struct CheckPoint {
    BodyPoint point;
    double radius_m = 0.0;
  };
  static void prepare_direct_step(BulletWorld& b);
  void step_multibody_directly();
  void read_state_from_bullet();
  void write_base_to_bullet();
  void measure_contacts();
  void update_floating_view(control::DynamicsView& view);
  void fill_frames(control::DynamicsView& view, std::uint64_t frame_jacobians = ~std::uint64_t{0});
  void ensure_kinematics();

  const RobotModel& model_;
  WorldOptions options_;
  bool plant_friction_ = false;
  std::unique_ptr<BulletWorld> bullet_;
  DynamicsWorkspace workspace_;
  bool kinematics_valid_ = false;
  Eigen::VectorXd q_, qd_;
  BaseState base_;
  double time_s_ = 0.0;
  struct Foot {
    BodyPoint frame;                    // the contact frame's origin on its body
    Eigen::Matrix3d in_body = Eigen::Matrix3d::Identity();  // its axes in the body frame
    Eigen::Vector3d half_extents_m = Eigen::Vector3d::Zero();
    ContactWrench wrench;
  };
  std::vector<Foot> feet_;
  bool has_ground_ = false;
  double ground_height_m_ = 0.0;
  Eigen::Matrix<double, 3, Eigen::Dynamic> foot_linear_, foot_angular_;  // floating_dynamics' scratch
  std::vector<Obstacle> obstacles_;
  std::vector<BodyPoint> frames_;
  struct OrientationFrame {
    int body = -1;
    Eigen::Matrix3d in_body = Eigen::Matrix3d::Identity();
  };
  std::vector<OrientationFrame> orientations_;
  bool center_of_mass_ = false;
  std::vector<CheckPoint> check_points_;
  std::vector<BoundingSphere> spheres_;  // index 0: the base, i + 1: body i
  std::vector<std::vector<Capsule>> capsules_;  // per shape, as BulletWorld::body_shapes
  std::vector<int> link_checks_;
  std::vector<std::pair<int, int>> self_pairs_;
  long measured_pairs_ = 0, culled_pairs_ = 0;
  Pose body_pose(int body) const;  // needs ensure_kinematics() first
  double sphere_bound(int body, const Obstacle& obstacle) const;
  double capsule_obstacle_bound(const Capsule& capsule, const Pose& pose, const Obstacle& obstacle) const;
};

}  // namespace safeprio::engine
