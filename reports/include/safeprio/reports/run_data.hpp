// The files of a run directory (`safeprio optimize`, docs/FORMATS.md), read
// leniently: a missing or corrupt file leaves its part empty with a message,
// so every figure can still be drawn and say what is missing.
#pragma once

#include "safeprio/reports/csv.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace safeprio::reports {

struct JointInfo {
  std::string name;
  double lower_rad = 0, upper_rad = 0;  ///< position limits
  double velocity_rad_s = 0;            ///< |q̇| limit (0 = unknown)
  double effort_Nm = 0;                 ///< |u| limit (0 = unknown)
};

struct ObstacleInfo {
  std::string name;
  std::string type;  ///< "box", "sphere" (anything else is drawn as its centre)
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d half_extents_m = Eigen::Vector3d::Zero();
  double radius_m = 0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< world ← obstacle
};

struct Repetition {
  int rep = 0;
  std::uint64_t seed = 0;
  double best_fitness = 0;
  long violations = 0;
  long evaluations = 0;
  long unsafe_evaluations = -1;  ///< -1: not recorded (a run before unsafe counting)
};

/// One of the best solution's K rollouts (result.json robustness.best_rollouts).
struct RobustRollout {
  int rollout = 0;  ///< k, 0 the nominal robot
  double fitness = 0;
  long violations = 0;
  std::string status;
};

/// result.json.
struct RunResult {
  std::string scenario, algo, version;
  std::uint64_t seed = 0;
  double start_fitness = 0, best_fitness = 0;
  /// How the re-simulated best ended: "" (its whole episode), "diverged at
  /// t = … s: …" (a foot lost contact, a non-finite state, …) or "stopped at
  /// first violation at t = … s", the engine's RolloutResult::status;
  /// nullopt when result.json has no best_status.
  std::optional<std::string> best_status;
  std::vector<double> constraints;
  std::vector<std::string> constraint_names;
  long violations = 0, evaluations = 0, objective_evaluations = 0;
  double wall_s = 0;
  /// Unsafe executions (docs/SAFE_LEARNING.md): evaluations whose rollout
  /// violated a constraint or stopped early, their fraction and summed
  /// violation, and per perturbed rollout; -1 / NaN when not recorded.
  long unsafe_evaluations = -1, rollouts = -1, unsafe_rollouts = -1;
  double unsafe_fraction = std::numeric_limits<double>::quiet_NaN();
  double unsafe_violation = std::numeric_limits<double>::quiet_NaN();
  std::vector<Repetition> repetitions;
  std::vector<JointInfo> joints;
  std::vector<std::string> tasks, checkpoints;
  std::vector<ObstacleInfo> obstacles;
  double clearance_m = 0;
  /// The robustness block (docs/ROBUSTNESS.md): K (0 without the block), the
  /// aggregation and the aggregate fitness the optimizer ranked by, and the
  /// best's K rollouts (K > 1 runs only).
  int robust_rollouts = 0;
  std::string robust_fitness;
  double robust_aggregate_fitness = 0;
  std::vector<RobustRollout> best_rollouts;
};

/// A task target of config.yaml (the goal marked in the path figures).
struct TaskTarget {
  std::string task, frame;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
};

/// A foot of config.yaml's `contacts.feet` (docs/SCENARIOS.md "Standing"):
/// a box sole whose frame sits at the centre of its lower face, z into the sole.
struct FootInfo {
  std::string frame;
  Eigen::Vector3d size_m = Eigen::Vector3d::Zero();  ///< full lengths [x, y, z]
};

/// config.yaml's `contacts` (a floating base), with the documented defaults.
struct ContactsInfo {
  double friction = 1.0;         ///< μ of sole against ground
  double ground_height_m = 0.0;  ///< z of the ground plane in the world
  std::vector<FootInfo> feet;
};

/// config.yaml's `constraints.balance` (docs/SCENARIOS.md "Standing"): the
/// margins and thresholds the balance figure draws and checks. A key left
/// out of the section takes the scenario's default (0.01 m, on, 10 N,
/// 0.01 m); a limit that is nullopt here is not drawn, except
/// min_base_height, whose default is half the base height at the start.
struct BalanceLimits {
  std::optional<double> cop_margin_m = 0.01;         ///< each CoP this far inside its sole's edges
  bool friction_cone = true;                         ///< tangential force ≤ μ × normal force
  std::optional<double> min_normal_force_N = 10.0;   ///< per foot
  std::optional<double> com_margin_m = 0.01;         ///< CoM projection this far inside the support polygon
  std::optional<double> min_base_height_m;           ///< root link origin above the ground (unset: half the start's)
};

/// What the figures use from config.yaml, the effective scenario.
struct ScenarioInfo {
  std::string name;
  std::filesystem::path urdf;  ///< robot.urdf, resolved against the run directory when relative
  std::vector<TaskTarget> targets;
  bool floating_base = false;             ///< robot.base: floating (or {type: floating})
  std::optional<ContactsInfo> contacts;   ///< `contacts`, when present
  std::optional<BalanceLimits> balance;   ///< `constraints.balance`, when present
  double duration_s = std::numeric_limits<double>::quiet_NaN();  ///< episode.duration
};

/// audit.json: the whole-geometry audit of the best solution (docs/GEOMETRY.md).
struct GeometryAuditInfo {
  bool touches = false;
  std::string summary;                   ///< one line, "geometry clear: …" or "GEOMETRY TOUCHES: …"
  int violated = 0;                      ///< the scenario's own constraints the audited rollout violates
  /// The closest approach of any link to any obstacle (m, < 0 inside it);
  /// NaN without obstacles or shapes.
  double closest_m = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::string> not_checked;  ///< moving links without collision geometry
};

struct RunData {
  std::filesystem::path dir;
  std::optional<RunResult> result;
  std::optional<CsvTable> log;      ///< log.csv
  std::optional<CsvTable> rollout;  ///< best_rollout.csv
  /// robust_rollouts.csv, the best's K rollouts (runs with K > 1 only; absent
  /// is no error: robust_error stays empty).
  std::optional<CsvTable> robust;
  std::optional<ScenarioInfo> scenario;  ///< config.yaml
  std::optional<GeometryAuditInfo> audit;  ///< audit.json (absent: the run was not audited)
  /// Why a part is empty, per file ("result.json: missing ...").
  std::string result_error, log_error, rollout_error, scenario_error, robust_error, audit_error;
};

/// Parses result.json text; throws InputError naming `source` and the key.
RunResult parse_run_result(const std::string& json_text, const std::string& source);
/// Parses config.yaml text; throws InputError naming `source` and the key.
ScenarioInfo parse_scenario_info(const std::string& yaml_text, const std::string& source,
                                 const std::filesystem::path& run_dir);
/// Never throws for bad files: their errors land in the *_error fields.
RunData load_run(const std::filesystem::path& dir);

}  // namespace safeprio::reports
