// The robot as a tree of rigid bodies, one per actuated joint.
//
// A RobotModel is built once (see urdf_loader.hpp) and is then shared
// read-only by every worker. Loading collapses the URDF tree: links joined by
// fixed joints, and whole subtrees behind locked joints, are merged into one
// rigid body, so body i is exactly "the rigid part moved by joint i". Joint
// (and body) order is the order of the actuated joints requested at load time,
// or the URDF's depth-first order when all movable joints are actuated; a
// body's parent always precedes it.
//
// Conventions (docs/ENGINE.md): SI units (m, kg, s, rad); the fixed base is
// the URDF root link, placed in the world at base_pose() (identity unless a
// scenario sets it); body frame i is the
// URDF frame of the child link of joint i, so at q_i = 0 it sits at
// `origin_in_parent_m` with orientation `rotation_in_parent`.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <string>
#include <unordered_map>
#include <vector>

namespace safeprio::engine {

/// A rigid transform: x_parent = rotation * x_child + translation_m.
struct Pose {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation_m = Eigen::Vector3d::Zero();

  Eigen::Vector3d apply(const Eigen::Vector3d& x) const { return rotation * x + translation_m; }
  Pose operator*(const Pose& child) const {
    return {rotation * child.rotation, rotation * child.translation_m + translation_m};
  }
  Pose inverse() const {
    return {rotation.transpose(), -(rotation.transpose() * translation_m)};
  }
};

enum class JointType { kRevolute, kPrismatic };

/// Limits of one joint; continuous joints have infinite position limits.
struct JointLimits {
  double lower = 0.0;     ///< rad (revolute) or m (prismatic)
  double upper = 0.0;     ///< rad or m
  double velocity = 0.0;  ///< rad/s or m/s (URDF value; 0 when absent)
  double effort = 0.0;    ///< N m or N (URDF value; 0 when absent)
};

/// Mass properties of a rigid body in its own frame.
struct MassProperties {
  double mass_kg = 0.0;
  Eigen::Vector3d com_m = Eigen::Vector3d::Zero();           ///< centre of mass, body frame
  Eigen::Matrix3d inertia_kgm2 = Eigen::Matrix3d::Zero();    ///< about the COM, body axes
};

enum class ShapeType { kBox, kSphere, kCylinder, kConvexHull };

/// One collision shape of a body. Mesh shapes are stored as a reduced convex
/// hull (collision margin 0) whose distance error against the full hull of the
/// mesh is `hull_error_m`.
struct CollisionShape {
  ShapeType type = ShapeType::kBox;
  Pose pose;                                          ///< shape frame in the body frame
  Eigen::Vector3d half_extents_m = Eigen::Vector3d::Zero();  ///< box
  double radius_m = 0.0;                              ///< sphere, cylinder
  double length_m = 0.0;                              ///< cylinder, along the shape's z axis
  std::vector<Eigen::Vector3d> vertices_m;            ///< convex hull, shape frame (scaled)
  std::string source;                                 ///< link name and mesh file, for messages
  std::size_t mesh_vertices = 0;                      ///< vertices in the mesh file
  std::size_t full_hull_vertices = 0;                 ///< vertices of its exact convex hull
  double hull_error_m = 0.0;                          ///< max distance of the full hull from the reduced one
};

/// The rigid part moved by one actuated joint.
struct Body {
  std::string joint_name;
  std::string link_name;          ///< URDF child link of the joint (defines the body frame)
  int parent = -1;                ///< parent body index, -1 = the fixed base
  JointType type = JointType::kRevolute;
  Eigen::Matrix3d rotation_in_parent = Eigen::Matrix3d::Identity();  ///< at q = 0
  Eigen::Vector3d origin_in_parent_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< unit joint axis, body frame
  JointLimits limits;
  MassProperties mass;            ///< merged mass of every link rigidly attached
  std::vector<CollisionShape> shapes;
};

/// A URDF link after merging: the body it belongs to and where it sits on it.
struct LinkFrame {
  std::string name;
  int body = -1;        ///< -1 = the fixed base
  Pose in_body;         ///< link frame in the body frame
  double mass_kg = 0.0; ///< this link's own mass (before merging)
};

/// A frame or check point on the robot: a point fixed on a body.
struct BodyPoint {
  int body = -1;                                        ///< -1 = the fixed base
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();   ///< in the body frame
};

/// A movable URDF joint that was not selected, frozen at a position.
struct LockedJoint {
  std::string name;
  double position = 0.0;  ///< rad or m
};

/// How far a joint origin lies from the collision shapes of the two links it
/// joins (0 inside, +infinity for a link without shapes). A joint sits on at
/// least one of them, so a large `distance_m()` means a mesh loaded in the
/// wrong frame, unit or scale.
struct JointClearance {
  std::string joint;
  std::string parent_link;
  std::string child_link;
  double parent_distance_m = 0.0;
  double child_distance_m = 0.0;
  double distance_m() const { return parent_distance_m < child_distance_m ? parent_distance_m : child_distance_m; }
};

/// What loading did beyond reading the file, for `safeprio model --check`:
/// each entry is one sentence naming the link or joint concerned.
struct LoadReport {
  std::vector<std::string> merged;    ///< links merged into one body, link tensors judged on the merged body
  std::vector<std::string> repaired;  ///< inertia tensors changed (--inertia repair)
  std::vector<std::string> ignored;   ///< data not simulated: zero-mass inertias, mimic couplings, warned tensors
  std::vector<JointClearance> clearances;  ///< filled when LoadOptions::check is set
};

class RobotModel {
 public:
  /// Number of actuated joints (= bodies).
  int dof() const { return static_cast<int>(bodies_.size()); }
  const std::vector<Body>& bodies() const { return bodies_; }
  const Body& body(int i) const { return bodies_[static_cast<std::size_t>(i)]; }
  /// The bodies whose joints move body i: i, its parent, …, the root body
  /// (Featherstone's support set, in descending index order). A contiguous
  /// list, so walking a chain does not wait on one parent load per joint.
  const std::vector<int>& supports(int i) const { return supports_[static_cast<std::size_t>(i)]; }
  /// Mass and shapes of the fixed base (root link plus everything fixed to it).
  const MassProperties& base_mass() const { return base_mass_; }
  const std::vector<CollisionShape>& base_shapes() const { return base_shapes_; }
  const std::vector<LinkFrame>& links() const { return links_; }
  const std::vector<LockedJoint>& locked_joints() const { return locked_; }

  std::vector<std::string> joint_names() const;
  /// Index of an actuated joint; throws std::invalid_argument naming the model.
  int joint_index(const std::string& name) const;
  /// Index into links(); throws std::invalid_argument when absent.
  int link_index(const std::string& name) const;
  bool has_link(const std::string& name) const { return link_by_name_.count(name) != 0; }

  /// Adds a named point fixed on a link (e.g. a check point). The name must
  /// not clash with another point, nor with a link other than `link` itself:
  /// a point named after its own link shadows the link's origin (the name
  /// then means the point, the link's axes are unchanged). Call before
  /// sharing the model.
  void add_point(const std::string& name, const std::string& link, const Eigen::Vector3d& offset_m);
  /// Resolves a link name or a point name to a point on a body (the link
  /// origin for links); throws std::invalid_argument when unknown.
  BodyPoint point(const std::string& name) const;
  const std::unordered_map<std::string, BodyPoint>& named_points() const { return points_; }

  double total_mass_kg() const;
  /// Pose of the fixed base (the URDF root link) in the world; identity
  /// unless set (a scenario's robot.base). Call before sharing the model.
  const Pose& base_pose() const { return base_pose_; }
  void set_base_pose(const Pose& pose) { base_pose_ = pose; }
  /// Replaces body `body`'s mass properties (a perturbed copy of a model,
  /// engine/rollout perturbation.hpp); throws std::invalid_argument for a bad index, a
  /// negative mass or a non-finite value. Call before sharing the model.
  void set_body_mass(int body, const MassProperties& mass);
  /// Pose of link `index` (into links()) in the world at q, by forward
  /// kinematics; throws std::invalid_argument for a bad index or size.
  Pose link_pose(int index, const Eigen::VectorXd& q) const;
  const std::string& name() const { return name_; }
  const std::string& source_file() const { return source_file_; }
  double load_time_s() const { return load_time_s_; }
  const LoadReport& load_report() const { return report_; }

  /// Joint-space vectors sized dof(): lower/upper position, velocity, effort limits.
  Eigen::VectorXd lower_limits() const;
  Eigen::VectorXd upper_limits() const;
  Eigen::VectorXd velocity_limits() const;
  Eigen::VectorXd effort_limits() const;

 private:
  friend class ModelBuilder;
  std::string name_;
  std::string source_file_;
  double load_time_s_ = 0.0;
  LoadReport report_;
  std::vector<Body> bodies_;
  std::vector<std::vector<int>> supports_;
  MassProperties base_mass_;
  Pose base_pose_;
  std::vector<CollisionShape> base_shapes_;
  std::vector<LinkFrame> links_;
  std::vector<LockedJoint> locked_;
  std::unordered_map<std::string, int> joint_by_name_;
  std::unordered_map<std::string, int> link_by_name_;
  std::unordered_map<std::string, BodyPoint> points_;
};

/// The only writer of RobotModel: the loader (and tests) assemble bodies with
/// it, `finish()` validates and indexes them.
class ModelBuilder {
 public:
  explicit ModelBuilder(std::string name, std::string source_file = {});
  /// Appends a body; its parent must already exist. Returns its index.
  int add_body(Body body);
  void set_base(MassProperties mass, std::vector<CollisionShape> shapes);
  void add_link(LinkFrame link);
  void add_locked(LockedJoint joint);
  void set_load_time(double seconds);
  void set_load_report(LoadReport report);
  RobotModel finish();

 private:
  RobotModel model_;
};

}  // namespace safeprio::engine
