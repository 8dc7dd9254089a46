// The run directory's checkpoint.json (docs/FORMATS.md): what an interrupted
// `safeprio optimize` needs to continue to the same bytes as an uninterrupted
// run — every started repetition's optimizer state (which includes its RNG
// position, see optimize/random.hpp), its log bookkeeping and the log rows not
// yet in log.csv, plus a fingerprint of the experiment so a resume with
// another scenario, budget, seed or program version is refused.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace safeprio::engine {

/// A missing, unreadable or mismatching checkpoint (bad input: CLI exit 2).
class CheckpointError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Per-repetition running totals behind the log.csv columns.
struct LogTracker {
  double best_fitness = -std::numeric_limits<double>::infinity();
  double best_feasible = -std::numeric_limits<double>::infinity();
  long evaluations = 0;
  long objective_evaluations = 0;
  long iteration = 0;
  /// Evaluations whose execution was unsafe (optimize::Evaluation::unsafe),
  /// and the summed violation Σ_j max(0, g_j) of those executions.
  long unsafe_evaluations = 0;
  double unsafe_violation = 0.0;
  /// Rollouts executed (K per robust candidate, fewer after an early stop)
  /// and the unsafe ones among them; equal to the evaluation counts for K = 1.
  long rollouts = 0;
  long unsafe_rollouts = 0;
};

/// What identifies an experiment: a resume must match every field.
struct RunFingerprint {
  std::string config_hash;  ///< FNV-1a 64 of the effective config.yaml text, 16 hex digits
  std::string algo;
  std::uint64_t seed = 0;
  long budget = 0;
  int repetitions = 0;
  std::string version;

  bool operator==(const RunFingerprint&) const = default;
};

struct RepetitionCheckpoint {
  /// optimize::Optimizer::state() at an iteration boundary; null = not started.
  nlohmann::json optimizer_state;
  LogTracker tracker;
  /// This repetition's log.csv rows that are not in log.csv yet (repetitions
  /// are written to log.csv whole and in order).
  std::string log_rows;
  double wall_s = 0.0;  ///< time spent in this repetition so far

  bool started() const { return !optimizer_state.is_null(); }
};

struct Checkpoint {
  RunFingerprint fingerprint;
  std::uint64_t log_bytes = 0;  ///< valid prefix of log.csv: the header and the rows of finished repetitions
  long log_rows = 0;            ///< rows (without the header) in that prefix
  /// Control steps simulated by all sessions so far. Exact in the checkpoint
  /// of a stopped run; a periodic one written while several repetitions run
  /// also counts their steps since their own last snapshot (redone after a
  /// crash).
  long simulated_steps = 0;
  double wall_s = 0.0;          ///< wall time of all sessions so far
  int resumes = 0;              ///< sessions before this one minus one
  std::vector<RepetitionCheckpoint> repetitions;
};

/// 64-bit FNV-1a of `text` as 16 lower-case hex digits (a content check, not security).
std::string fnv1a64_hex(const std::string& text);

nlohmann::json to_json(const Checkpoint& checkpoint);
/// Parses and validates; `file` names it in messages. Throws CheckpointError.
Checkpoint checkpoint_from_json(const nlohmann::json& json, const std::string& file);

/// Writes `file` via a temporary in the same folder, fsync and a rename, so
/// the file is always either the previous or the new checkpoint, never a torn
/// one. Throws optimize::WriteError.
void write_checkpoint(const std::string& file, const Checkpoint& checkpoint);
/// Reads `file`; throws CheckpointError naming it when missing or corrupt.
Checkpoint read_checkpoint(const std::string& file);

/// Throws CheckpointError naming `file` and every field that differs.
void require_same_experiment(const RunFingerprint& checkpointed, const RunFingerprint& now, const std::string& file);

}  // namespace safeprio::engine
