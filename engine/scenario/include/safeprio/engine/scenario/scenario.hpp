// A scenario: the complete description of one experiment, read from YAML
// (assets/scenarios/*.yaml; the key reference is docs/SCENARIOS.md).
//
// Parsing validates everything that does not need the robot: types, sizes,
// ranges, unknown keys (with the nearest valid key suggested). Names that
// refer to the robot (frames, joints, check points) are checked when the
// rollout is built against the loaded model (rollout.hpp). Every error is a
// ScenarioError whose message starts "FILE:LINE: KEY.PATH: " and says what
// was expected.
#pragma once

#include "safeprio/control/unified_framework.hpp"
#include "safeprio/engine/model/obstacle.hpp"
#include "safeprio/engine/model/urdf_loader.hpp"
#include "safeprio/optimize/problem.hpp"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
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

struct RobotSpec {
  std::string urdf;                                ///< absolute path
  std::map<std::string, std::string> packages;     ///< package name → absolute dir
  std::vector<std::string> actuated_joints;        ///< empty: every movable joint
  std::map<std::string, double> locked_positions;  ///< rad or m
  std::vector<PointSpec> points;
  InertiaPolicy inertia = InertiaPolicy::kStrict;  ///< non-physical merged inertias (urdf_loader.hpp)
};

enum class TaskType { kCartesianPosition, kPosture };

struct TaskSpec {
  std::string key;      ///< "tasks[i]", for messages
  std::string name;
  TaskType type = TaskType::kCartesianPosition;
  std::string frame;    ///< link or point name (Cartesian tasks)
  Eigen::VectorXd target;  ///< m (Cartesian, dim 3) or rad (posture, dim dof)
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
  double clearance_m = 0.01;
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

struct Scenario {
  std::string name;
  std::string source_file;  ///< for messages; empty for in-memory text
  RobotSpec robot;
  Eigen::VectorXd q0, qd0;  ///< rad, rad/s
  std::vector<TaskSpec> tasks;
  PrioritySpec priorities;
  std::vector<Obstacle> obstacles;
  ConstraintSpec constraints;
  FitnessSpec fitness;
  EpisodeSpec episode;
  OptimizerSpec optimizer;
  int repetitions = 1;
  std::uint64_t seed = 1;

  int parameter_count() const { return priorities.rbf_per_task * static_cast<int>(tasks.size()); }
  optimize::Bounds bounds() const;
  /// "FILE: KEY: message", for errors found after parsing.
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
