// Regression tests of controller changes against stored best fitnesses
// (`safeprio regress`, docs/REGRESSION.md).
//
// A baseline file stores what one run of a scenario produced: the best
// parameters, their fitness φ, constraint values and violation count, and
// how the run was made (algorithm, seed, budget, repetitions, program
// version and commit). Checking it re-simulates the stored parameters (the
// replay check: does the controller still do the same with the same
// priorities?) and, for an optimization baseline, re-runs the optimization
// (does the optimizer still find priorities at least as good and safe?).
#pragma once

#include "safeprio/engine/experiment/experiment.hpp"
#include "safeprio/engine/scenario/scenario.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <iosfwd>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace safeprio::engine {

/// A missing, unreadable or malformed baseline; the message starts
/// "FILE: KEY: " and says what was expected.
class BaselineError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

inline constexpr const char* kBaselineFormat = "safeprio-baseline";
inline constexpr int kBaselineFormatVersion = 1;

enum class BaselineKind {
  kOptimization,  ///< replay check + optimization check
  kReplay,        ///< replay check only (e.g. a scenario's start point)
};

struct BaselineTolerances {
  /// Replay passes when |φ_new − φ_stored| ≤ replay_rel_tol · |φ_stored|.
  double replay_rel_tol = 1e-9;
  /// Optimization passes when φ_best_new ≥ φ_stored − fitness_drop_tol (φ units).
  double fitness_drop_tol = 0.01;
  /// Optimization also fails when more than this fraction of its rollouts
  /// were unsafe (docs/SAFE_LEARNING.md); absent: not checked.
  std::optional<double> max_unsafe_fraction;
  /// Every check also fails when the whole-geometry audit (docs/GEOMETRY.md)
  /// of its solution (the replayed stored one, the re-optimized best) finds
  /// a link touching an obstacle, whatever the scenario constrains.
  bool clear_geometry = false;
};

/// Who produced a baseline (or a check): program version, git commit, UTC date.
struct Provenance {
  std::string version = "unknown";
  std::string commit = "unknown";
  std::string date;  ///< ISO 8601 UTC, e.g. "2026-12-13T04:30:00Z"
};

/// The current UTC time as ISO 8601 ("YYYY-MM-DDTHH:MM:SSZ").
std::string utc_now_iso8601();

struct Baseline {
  std::string file;      ///< where it was read from / is written to (messages, relative paths)
  std::string scenario;  ///< as stored: absolute, or relative to the baseline file's folder
  /// What is known about the solution beyond its checks (e.g. its
  /// whole-geometry audit, docs/GEOMETRY.md); optional, kept on rewrite.
  std::string note;
  BaselineKind kind = BaselineKind::kOptimization;
  // How the optimization is re-run (kOptimization only).
  std::string algorithm;
  std::uint64_t seed = 1;
  long budget = 0;
  int repetitions = 1;
  // What the run produced.
  std::vector<double> params;
  double fitness = 0.0;              ///< φ of params (full rollout)
  std::vector<double> constraints;   ///< one per constraint, g ≤ 0 feasible
  int violations = 0;
  long evaluations = 0;              ///< 0 for a replay baseline
  Provenance provenance;
  BaselineTolerances tolerances;

  /// The scenario file to load: `scenario` resolved against the file's folder.
  std::string scenario_path() const;
};

/// Reads and validates a baseline file (unknown keys are rejected with the
/// nearest valid key suggested). Throws BaselineError.
Baseline read_baseline(const std::string& path);
/// Same from parsed JSON; `file` names it in messages and resolves the scenario.
Baseline baseline_from_json(const nlohmann::json& json, const std::string& file);
/// In the documented key order (docs/REGRESSION.md).
nlohmann::ordered_json to_json(const Baseline& baseline);
/// Writes the baseline to baseline.file (pretty JSON, full double precision).
void write_baseline(const Baseline& baseline);

/// Loads the baseline's scenario with its optimization settings applied and
/// checks that the stored parameters and constraints fit it. Throws
/// BaselineError ("FILE: scenario: …", "FILE: params: …").
ScenarioModel load_baseline_scenario(const Baseline& baseline);

/// An optimization baseline from a run directory's result.json (the run's
/// algorithm, seed, budget, repetitions and best solution) to be written at
/// `file`; the scenario path is stored relative to `file`'s folder.
Baseline baseline_from_result(const nlohmann::json& result, const std::string& result_label,
                              const std::string& scenario_file, const std::string& file,
                              const Provenance& provenance, const BaselineTolerances& tolerances);
/// A replay baseline of the scenario's optimizer.start (simulated here).
Baseline baseline_from_start(const std::string& scenario_file, const std::string& file,
                             const Provenance& provenance, const BaselineTolerances& tolerances);

enum class CheckKind { kReplay, kOptimization };
const char* check_name(CheckKind kind);

struct CheckResult {
  CheckKind kind = CheckKind::kReplay;
  bool passed = false;
  double stored_fitness = 0.0;
  double fitness = 0.0;        ///< replayed φ, or the re-optimized best φ
  double difference = 0.0;     ///< fitness − stored_fitness
  double tolerance = 0.0;      ///< replay: the allowed |difference|; optimization: the allowed drop
  int stored_violations = 0;
  int violations = 0;
  bool improved = false;       ///< optimization: difference > 0
  long evaluations = 0;        ///< optimization: evaluations of the new run
  /// optimization: the new run's unsafe rollouts and their fraction of its evaluations
  long unsafe_evaluations = 0;
  double unsafe_fraction = std::numeric_limits<double>::quiet_NaN();
  double wall_s = 0.0;
  std::string status;          ///< the rollout's status ("" or why it ended early)
  /// With clear_geometry: the audit's line and whether a link touches (−1: not audited).
  std::string geometry;
  int touches = -1;
  std::string reason;          ///< why it failed ("" when passed)
};

struct BaselineOutcome {
  std::string file;
  std::string scenario;                    ///< resolved path
  std::vector<CheckResult> checks;         ///< replay first, then optimization if run
  std::string run_dir;                     ///< the optimization's run directory ("" when none)
  // What --update stores.
  std::vector<double> params;
  double fitness = 0.0;
  std::vector<double> constraints;
  int violations = 0;                      ///< −1: the optimization could not run
  long evaluations = 0;
  bool passed() const;
};

struct RegressionOptions {
  bool replay_only = false;   ///< skip the optimization checks
  int threads = 1;            ///< for the optimization (< 1: all cores); results do not depend on it
  std::string run_dir;        ///< the optimization's run directory ("" = write nothing)
  std::string version = "unknown";  ///< for result.json of the run
};

/// Runs the checks of one baseline. Throws BaselineError for a baseline that
/// does not fit its scenario; a failing check is a result, not an exception.
BaselineOutcome check_baseline(const Baseline& baseline, const RegressionOptions& options);

/// One line per check: "PASS rb1.json replay: φ … (stored …, |Δ| … ≤ tol …), 0 violations (stored 0)".
std::string describe(const BaselineOutcome& outcome, const CheckResult& check);

/// regression.json: per baseline and check, and the summary.
nlohmann::ordered_json regression_json(const std::vector<BaselineOutcome>& outcomes, const Provenance& provenance);

/// The baseline rewritten from a check's results (new solution, provenance;
/// scenario, kind, run settings and tolerances kept). Throws BaselineError
/// when the new best is infeasible: an unsafe solution is never stored.
Baseline updated_baseline(const Baseline& baseline, const BaselineOutcome& outcome, const Provenance& provenance);

}  // namespace safeprio::engine
