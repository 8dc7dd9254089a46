// The experiment driver: optimizer × batch evaluator × repetitions, and the
// run directory (docs/FORMATS.md: config.yaml, log.csv, result.json,
// best_rollout.csv).
#pragma once

#include "safeprio/engine/batch/remote_evaluator.hpp"
#include "safeprio/engine/rollout/rollout.hpp"
#include "safeprio/engine/scenario/scenario_model.hpp"
#include "safeprio/optimize/optimizer.hpp"

#include <nlohmann/json.hpp>

#include <atomic>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace safeprio::engine {

/// The optimizer settings a scenario asks for: its box, start, step
/// (exploration × box width), budget and options, for `constraint_count`
/// constraints (the seed is set per repetition).
optimize::OptimizerSettings optimizer_settings(const Scenario& scenario, int constraint_count);

/// The stop file of a run directory (ExperimentOptions::stop_file).
inline constexpr const char* kStopFileName = "STOP";

struct ExperimentOptions {
  int threads = 1;            ///< shared by the repetitions and each one's candidates; < 1: all cores
  std::string out_dir;        ///< empty: write nothing
  bool progress = false;      ///< progress line on `progress_stream`
  std::ostream* progress_stream = nullptr;
  std::string version = "unknown";  ///< program version for result.json
  int record_stride = 10;     ///< best_rollout.csv: every n-th control step
  /// Write out_dir/checkpoint.json each time a repetition has done this many
  /// evaluations since its last snapshot, and when a repetition finishes
  /// (0 = only when stopped early).
  long checkpoint_every = 0;
  /// Stop once this call has done this many evaluations (summed over the
  /// repetitions; 0 = no limit): checkpoint and return RunStatus::kStopped.
  long stop_after = 0;
  /// Continue from out_dir/checkpoint.json instead of starting afresh. A
  /// directory without a checkpoint but with this experiment's result is
  /// complete (RunStatus::kAlreadyComplete); one where the earlier session
  /// died before its first checkpoint starts again from the beginning.
  bool resume = false;
  /// Start afresh in an out_dir that holds a run (without it, such a
  /// directory is refused with RunDirectoryError).
  bool force = false;
  /// Polled at every iteration boundary; non-zero (a signal number) stops the
  /// run like stop_after, with RunStatus::kInterrupted.
  const std::atomic<int>* interrupt = nullptr;
  /// Also poll out_dir/STOP (kStopFileName) at every iteration boundary: once
  /// the file exists the run checkpoints, removes it and returns
  /// RunStatus::kStopRequested. A stop request that needs no signal: under
  /// mpirun, whose forwarding of Ctrl-C can lag by seconds (docs/MPI.md).
  bool stop_file = false;
  /// Evaluation slots in other processes (engine/batch/mpi_cluster.hpp) that share
  /// every batch with the local threads; results do not depend on them.
  const RemoteEvaluator* remote = nullptr;
};

enum class RunStatus {
  kComplete,     ///< every repetition finished; the run directory is complete
  kStopped,      ///< options.stop_after reached; checkpoint written
  kInterrupted,  ///< options.interrupt set; checkpoint written
  kStopRequested,  ///< options.stop_file: out_dir/STOP appeared; checkpoint written, STOP removed
  kAlreadyComplete,  ///< options.resume of a complete run directory: nothing was done
};

/// A run directory that cannot be used: another process holds it, or it
/// holds a run that a new one would replace (bad input: CLI exit 2).
class RunDirectoryError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// What a run directory holds.
enum class RunDirectoryState {
  kAbsent,        ///< no such directory
  kNoRun,         ///< no checkpoint.json and no result.json (empty, or a run that died before checkpointing)
  kCheckpointed,  ///< checkpoint.json: resumable
  kComplete,      ///< result.json and best_rollout.csv, no checkpoint.json
};

/// The unsafe executions of a run (docs/SAFE_LEARNING.md): evaluations whose
/// rollout violated a constraint value or stopped early
/// (optimize::Evaluation::unsafe), their summed violation, and the same per
/// perturbed rollout of a robust scenario (rollouts = evaluations for K = 1).
struct UnsafeCounts {
  long evaluations = 0;
  long unsafe = 0;
  double violation = 0.0;
  long rollouts = 0;
  long unsafe_rollouts = 0;

  double fraction() const { return optimize::unsafe_fraction(unsafe, evaluations); }
  double rollout_fraction() const { return optimize::unsafe_fraction(unsafe_rollouts, rollouts); }
  UnsafeCounts& operator+=(const UnsafeCounts& o) {
    evaluations += o.evaluations;
    unsafe += o.unsafe;
    violation += o.violation;
    rollouts += o.rollouts;
    unsafe_rollouts += o.unsafe_rollouts;
    return *this;
  }
};

struct RepetitionResult {
  int rep = 0;
  std::uint64_t seed = 0;
  optimize::OptimizerResult optimizer;
  double best_fitness = std::numeric_limits<double>::quiet_NaN();  ///< φ at optimizer.x_best
  int violations = 0;
  UnsafeCounts unsafe;  ///< of the optimizer's evaluations (log.csv's last row)
  double wall_s = 0.0;
};

struct ExperimentResult {
  Eigen::VectorXd start_params;
  RolloutResult start;            ///< full rollout of the start
  std::vector<RepetitionResult> repetitions;
  int best_rep = -1;              ///< the repetition whose best is reported
  Eigen::VectorXd best_params;
  RolloutResult best;             ///< full, recorded rollout of best_params
  /// K > 1 (robustness): full, recorded rollouts k = 0 … K−1 of best_params on
  /// the training perturbations (rollout 0 nominal, equal to `best`); empty for K = 1.
  std::vector<RolloutResult> best_rollouts;
  long evaluations = 0;
  long objective_evaluations = 0;
  UnsafeCounts unsafe;            ///< summed over the repetitions
  long simulated_steps = 0;
  double wall_s = 0.0;
  nlohmann::json json;            ///< result.json (empty unless kComplete)
  RunStatus status = RunStatus::kComplete;
  int interrupt_signal = 0;       ///< the value read from options.interrupt
  long session_evaluations = 0;   ///< evaluations done by this call (the rest were restored)
  std::string checkpoint_file;    ///< where a stopped run can be resumed from
};

/// Runs scenario.repetitions independent optimizations (seeds from
/// optimize::repetition_seed(scenario.seed, rep)), concurrently on
/// options.threads threads, and, when out_dir is set, writes the run
/// directory. Results are bitwise identical for any thread count, and a run
/// stopped and resumed (any number of times) ends with the same files as an
/// uninterrupted one. Throws ScenarioError when the algorithm is unknown or
/// needs a feasible start (optimize::Optimizer::needs_feasible_start) and the
/// start is infeasible, CheckpointError when a resume finds no valid
/// checkpoint of this experiment.
ExperimentResult run_experiment(const ScenarioModel& model, const ExperimentOptions& options);

/// The log.csv header for a problem of `dimension` parameters.
std::string log_header(int dimension);

}  // namespace safeprio::engine
