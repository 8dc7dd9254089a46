// A scenario: the complete description of one experiment, read from YAML
// (assets/scenarios/*.yaml; the key reference is docs/SCENARIOS.md).
//
// Parsing validates everything that does not need the robot: types, sizes,
// ranges, unknown keys (with the nearest valid key suggested). Names that
// refer to the robot (frames, joints, check points) are checked when the
// rollout is built against the loaded model (rollout.hpp). Every error is a
// ScenarioError whose message starts "FILE:LINE: KEY.PATH: " and says what
// was expected; errors found against the model keep the line through
// Scenario::key_lines.
#pragma once

#include "safeprio/control/unified_framework.hpp"
#include "safeprio/engine/model/obstacle.hpp"
#include "safeprio/engine/model/urdf_loader.hpp"
#include "safeprio/optimize/problem.hpp"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace safeprio::engine {

class ScenarioError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// A named point fixed on a link (check points, task points off a link origin).
struct PointSpec {
  std::string name;
  std::string link;
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();
};

/// R = R_z(yaw) R_y(pitch) R_x(roll) for rpy = (roll, pitch, yaw) in rad (the URDF convention).
Eigen::Matrix3d rotation_from_rpy(const Eigen::Vector3d& rpy_rad);

/// A pose as the file gives it: position and a unit quaternion (x, y, z, w).
struct PoseSpec {
  Eigen::Vector3d xyz_m = Eigen::Vector3d::Zero();
  Eigen::Vector4d quaternion_xyzw = Eigen::Vector4d(0, 0, 0, 1);
  bool is_identity() const { return xyz_m.isZero(0.0) && quaternion_xyzw == Eigen::Vector4d(0, 0, 0, 1); }
  /// The rigid transform (the quaternion normalized).
  Pose pose() const;
  static PoseSpec from(const Pose& pose);
};

/// robot.base.type: bolted to the world at `base` (the paper's experiments)
/// or a free 6-DOF body starting there (docs/SCENARIOS.md).
enum class BaseType { kFixed, kFloating };

struct RobotSpec {
  std::string urdf;                                ///< absolute path
  std::map<std::string, std::string> packages;     ///< package name → absolute dir
  std::vector<std::string> actuated_joints;        ///< empty: every movable joint
  std::map<std::string, double> locked_positions;  ///< rad or m
  std::vector<PointSpec> points;
  InertiaPolicy inertia = InertiaPolicy::kStrict;  ///< non-physical merged inertias (urdf_loader.hpp)
  /// The link whose frame at q0 `base` places in the world (docs/SCENARIOS.md
  /// "Where the robot stands"); empty: the root link. ScenarioModel resolves
  /// it: its scenario() holds the root's pose in `base` and no world_frame.
  std::string world_frame;
  PoseSpec base;  ///< pose of world_frame (default: the root link) in the world
  BaseType base_type = BaseType::kFixed;
};

enum class TaskType { kCartesianPosition, kPosture, kCartesianOrientation, kCenterOfMass };

struct TaskSpec {
  std::string key;      ///< "tasks[i]", for messages
  std::string name;
  TaskType type = TaskType::kCartesianPosition;
  std::string frame;    ///< link or point name (Cartesian position and orientation tasks)
  /// m (Cartesian position, centre of mass: dim 3), rad (posture: dim dof),
  /// or the target rotation as roll, pitch, yaw in rad (orientation: dim 3).
  Eigen::VectorXd target;
  Eigen::VectorXd kp;      ///< 1/s², one value per task row (a scalar is broadcast)
  Eigen::VectorXd kd;      ///< 1/s
  control::TaskTorqueSettings torque;
};

struct PrioritySpec {
  int rbf_per_task = 5;
  double width_s = 0.0;   ///< 0: the default rule T / (2 (n_r − 1))
  double lower = -14.0;   ///< search box of every π_ik
  double upper = 14.0;
};

/// How a constraint's samples g(t) become one value.
enum class Aggregation {
  kIntegral,  ///< Σ_t max(0, g(t)) (the authors'): 0 when feasible, > 0 otherwise
  kMax,       ///< max_t g(t): signed, also says how close a feasible run came
};

/// constraints.balance (docs/SCENARIOS.md "Standing"; the definitions of
/// every value g in docs/ENGINE.md "Balance constraints"): a floating base only.
struct BalanceSpec {
  bool enabled = false;
  double cop_margin_m = 0.01;         ///< each CoP this far inside its sole's edges
  bool friction_cone = true;          ///< tangential force ≤ μ normal force (μ = contacts.friction)
  double min_normal_force_N = 10.0;   ///< per foot
  double com_margin_m = 0.01;         ///< CoM projection this far inside the support polygon
  /// Root link origin above the ground; unset: half its height at the
  /// seated start (resolved per rollout worker).
  std::optional<double> min_base_height_m;
};

struct ConstraintSpec {
  Aggregation aggregation = Aggregation::kMax;
  int sample_stride = 10;  ///< evaluate every n-th control step
  bool joint_position = true;
  Eigen::VectorXd joint_lower, joint_upper;  ///< rad; empty: the URDF limits
  bool joint_velocity = false;
  Eigen::VectorXd velocity_limits;           ///< rad/s, symmetric; empty: URDF
  bool torque = true;
  Eigen::VectorXd torque_limits;             ///< N m, symmetric; empty: URDF
  std::vector<std::string> check_points;     ///< link or point names; × every obstacle
  double clearance_m = 0.01;                 ///< check points, and links without their own
  /// Link geometry (docs/GEOMETRY.md): the collision shapes of these links'
  /// bodies × every obstacle. `all_links`: every moving body with shapes
  /// (the default of an obstacle_distance block without check points).
  bool all_links = false;
  std::vector<std::string> links;            ///< link names (when !all_links)
  /// `link_clearance: 0.01` sets every link's (NaN: clearance_m);
  /// `link_clearance: {LINK: m}` some links' (the others: clearance_m).
  double link_clearance_all_m = std::numeric_limits<double>::quiet_NaN();
  std::map<std::string, double> link_clearance_m;
  /// Self-collision: shapes of every pair of moving bodies except parent and
  /// child, pairs closer than self_clearance_m at q0, and `self_exclude`.
  /// Unset (not given): ScenarioModel turns it on where links are
  /// constrained on a robot whose tree branches into two or more arms
  /// (docs/GEOMETRY.md), off otherwise; its scenario() holds the outcome.
  std::optional<bool> self_collision;
  double self_clearance_m = 0.005;
  std::vector<std::pair<std::string, std::string>> self_exclude;  ///< link names
  BalanceSpec balance;
  bool has_links() const { return all_links || !links.empty(); }
  bool has_geometry() const { return has_links() || self_collision.value_or(false); }
};

enum class FitnessTermType { kTracking, kEffort };
enum class ErrorNorm { kL1, kL2, kL2Squared };

/// One term S_j of φ = −Σ_j weight_j · min(S_j, clip_j) / scale_j; S_j sums
/// over the control steps k with k % stride == 0 (docs/SCENARIOS.md).
struct FitnessTerm {
  FitnessTermType type = FitnessTermType::kTracking;
  /// tracking: Cartesian tasks' names; S sums the error norms of all of them
  /// (one clip on the sum, the paper's Eq. 6).
  std::vector<std::string> tasks;
  int stride = 10;            ///< this term's sampling stride (file default: fitness.stride)
  ErrorNorm norm = ErrorNorm::kL1;
  double weight = 0.5;
  double clip = std::numeric_limits<double>::infinity();
  double scale = 1.0;
};

struct FitnessSpec {
  int stride = 10;  ///< sum over every n-th control step
  std::vector<FitnessTerm> terms;
};

struct EpisodeSpec {
  double duration_s = 20.0;
  double dt_s = 1e-3;
  /// |q̇_i| above this ends the rollout as diverged (rad/s).
  double divergence_velocity = 100.0;
  /// Stop at the first violated constraint when the optimizer only needs
  /// feasibility first (EvaluationMode::kConstraintsFirst).
  bool stop_at_first_violation = true;
  int steps() const;
};

struct OptimizerSpec {
  std::string algorithm = "cmaes11-constrained";
  long budget = 400;
  double exploration = 0.1;  ///< initial step = exploration × box width
  Eigen::VectorXd start;     ///< feasible start (required by cmaes11-constrained)
  nlohmann::json options = nlohmann::json::object();
};

/// How the fitness values of the K rollouts of a candidate become one
/// (docs/ROBUSTNESS.md). φ is maximized, so the low values are the bad tail.
enum class FitnessAggregation {
  kMean,      ///< the mean of the K values
  kQuantile,  ///< the lower `level`-quantile: φ_(⌈level·K⌉) of the sorted values
  kCvar,      ///< conditional value at risk: the mean of the ⌈level·K⌉ lowest values
};

/// Domain randomization (docs/ROBUSTNESS.md): every candidate is evaluated
/// on K rollouts, rollout 0 the nominal one and rollout k ≥ 1 a perturbed
/// robot and task drawn from (seed, k) only. Each family is off at 0.
struct RobustnessSpec {
  bool present = false;  ///< the file has a robustness section
  int rollouts = 1;      ///< K, including the nominal rollout 0
  std::uint64_t seed = 1;
  FitnessAggregation fitness = FitnessAggregation::kMean;
  double level = 0.25;   ///< quantile / CVaR level in (0, 1]
  /// Constraints-first early stop: rollouts run in fixed chunks of this many,
  /// and a chunk with a violated rollout ends the candidate's evaluation.
  int chunk = 4;
  double mass = 0.0;              ///< relative: every body's mass and inertia × (1 + U(−mass, mass))
  double com_m = 0.0;             ///< every body's centre of mass + U(−com, com) per axis (m)
  Eigen::Vector2d damping_Nms = Eigen::Vector2d::Zero();  ///< per joint d ~ U(lo, hi) (N m s/rad)
  Eigen::Vector2d friction_Nm = Eigen::Vector2d::Zero();  ///< per joint Coulomb c ~ U(lo, hi) (N m)
  double friction_velocity_radps = 0.05;                  ///< tanh smoothing of the Coulomb friction
  double q0_rad = 0.0;            ///< start q0 + U(−q0, q0) per joint (rad)
  double target_m = 0.0;          ///< every cartesian_position target + U(−target, target) per axis (m)
  double torque_noise_Nm = 0.0;   ///< σ of N(0, σ²) added to every applied torque at every step
  double delay = 0.0;             ///< probability that a rollout applies each torque one step late
  double obstacle_m = 0.0;        ///< obstacle centres + U(−a, a) per axis; planes: offset + U(−a, a) (m)

  bool has_plant_change() const {
    return mass > 0.0 || com_m > 0.0 || damping_Nms(1) > 0.0 || friction_Nm(1) > 0.0;
  }
};

const char* fitness_aggregation_name(FitnessAggregation aggregation);

/// One foot of a floating base: a box sole whose lower face is centred on
/// `frame` (a link or point name), the frame's z into the box.
struct FootSpec {
  std::string frame;
  Eigen::Vector3d size_m = Eigen::Vector3d::Zero();  ///< full lengths along the frame's x, y, z
};

/// The ground and the feet of a floating base (docs/SCENARIOS.md "Standing").
struct ContactSpec {
  double friction = 1.0;        ///< Coulomb μ of sole against ground
  double ground_height_m = 0.0; ///< the ground plane z = height, world frame
  std::vector<FootSpec> feet;   ///< empty: no contacts section
};

/// A push (docs/SCENARIOS.md "Disturbances"): a constant force in world
/// axes on a point fixed on a link, during [start, start + duration).
struct DisturbanceSpec {
  std::string link;
  Eigen::Vector3d force_N = Eigen::Vector3d::Zero();  ///< world axes
  Eigen::Vector3d point_m = Eigen::Vector3d::Zero();  ///< in the link's frame (its origin by default)
  double start_s = 0.0;
  double duration_s = 0.0;
};

struct Scenario {
  std::string name;
  std::string source_file;  ///< for messages; empty for in-memory text
  RobotSpec robot;
  Eigen::VectorXd q0, qd0;  ///< rad, rad/s
  std::vector<TaskSpec> tasks;
  PrioritySpec priorities;
  std::vector<Obstacle> obstacles;
  ContactSpec contacts;
  std::vector<DisturbanceSpec> disturbances;
  ConstraintSpec constraints;
  FitnessSpec fitness;
  EpisodeSpec episode;
  OptimizerSpec optimizer;
  RobustnessSpec robustness;
  int repetitions = 1;
  std::uint64_t seed = 1;

  int parameter_count() const { return priorities.rbf_per_task * static_cast<int>(tasks.size()); }
  optimize::Bounds bounds() const;
  /// Line (1-based) of every key path and list item of the file as the
  /// parser saw it ("robot.locked_joints.j", "initial_state.q[6]"), so that
  /// errors found after parsing still name the line.
  std::map<std::string, int> key_lines;

  /// "FILE:LINE: KEY: ", for errors found after parsing. The line is that of
  /// `key`, of its `_deg` twin, or of the nearest enclosing key the file has.
  std::string error_prefix(const std::string& key) const;
};

/// Reads and validates a scenario file; relative paths resolve against its folder.
Scenario load_scenario(const std::string& path);
/// Same from text: `label` names it in messages, `base_dir` resolves paths.
Scenario parse_scenario(const std::string& yaml, const std::string& label, const std::string& base_dir);
/// The effective scenario as YAML (SI units, absolute paths); parses back to
/// the same Scenario.
std::string to_yaml(const Scenario& scenario);

const char* aggregation_name(Aggregation aggregation);

/// Levenshtein distance, for "did you mean" suggestions.
int edit_distance(const std::string& a, const std::string& b);

}  // namespace safeprio::engine
