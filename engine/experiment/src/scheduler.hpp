// Runs an experiment's repetitions concurrently on the batch evaluator's
// thread arena. Each repetition is owned by one thread at a time; what they
// share (their snapshots, log.csv, the checkpoint, the progress line, the
// first error) is handed over at iteration boundaries.
#pragma once

#include "progress.hpp"
#include "run_directory.hpp"

#include "safeprio/engine/batch/batch_evaluator.hpp"
#include "safeprio/engine/experiment/checkpoint.hpp"
#include "safeprio/engine/experiment/experiment.hpp"
#include "safeprio/optimize/optimizer.hpp"

#include <atomic>
#include <chrono>
#include <cstdint>
#include <exception>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace safeprio::engine {

using Clock = std::chrono::steady_clock;

inline double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

/// A run's figures over all its sessions: this one plus, after a resume,
/// those its checkpoint recorded.
struct RunTotals {
  const RolloutProblem& problem;
  Clock::time_point started;   ///< this session
  double wall_before_s = 0.0;  ///< earlier sessions
  long steps_before = 0;       ///< earlier sessions
  int resumes = 0;

  double wall_s() const { return wall_before_s + seconds_since(started); }
  long simulated_steps() const { return steps_before + problem.simulated_steps(); }
};

/// A repetition between iterations.
struct Repetition {
  int rep = 0;
  std::uint64_t seed = 0;
  std::unique_ptr<optimize::Optimizer> optimizer;
  LogTracker tracker;
  std::string rows;  ///< log rows since the last snapshot
  long evaluations_since_snapshot = 0;
  double wall_before_s = 0.0;  ///< spent in earlier sessions
  Clock::time_point running_since;

  bool finished() const { return !optimizer->stop().empty(); }
};

struct SchedulerOptions {
  /// Checkpoint a repetition after this many evaluations since its last
  /// snapshot, and whenever one finishes (0: only when stopped early).
  long checkpoint_every = 0;
  long stop_after = 0;                          ///< ExperimentOptions::stop_after
  const std::atomic<int>* interrupt = nullptr;  ///< ExperimentOptions::interrupt
  std::string stop_file;                        ///< polled like interrupt (empty: none)
};

class RepetitionScheduler {
 public:
  /// `reps` and their `snapshots` (what the checkpoint restored, else
  /// unstarted) in repetition order. `directory` null: nothing is written.
  /// Borrows everything else for its lifetime.
  RepetitionScheduler(const Scenario& scenario, const BatchEvaluator& batch, std::vector<Repetition> reps,
                      std::vector<RepetitionCheckpoint> snapshots, RunDirectory* directory, ProgressLine& progress,
                      const RunTotals& totals, SchedulerOptions options);

  /// Runs every unfinished repetition until all finish (kComplete) or a stop
  /// is requested (kStopped, kInterrupted; the checkpoint is written then).
  /// Rethrows the first error of a repetition after the others stopped.
  RunStatus run();

  const std::vector<Repetition>& repetitions() const { return reps_; }
  /// Wall time a repetition took over all sessions.
  double wall_s(int rep) const { return snapshots_[static_cast<std::size_t>(rep)].wall_s; }
  /// Evaluations done in this session.
  long session_evaluations() const { return session_evaluations_.load(); }

 private:
  void run_repetition(Repetition& r);
  bool stop_requested();
  void request_stop(RunStatus cause);

  // These need mutex_ held.
  void snapshot_locked(Repetition& r, nlohmann::json state);
  void flush_finished_locked();
  void checkpoint_locked();

  const Scenario& scenario_;
  const BatchEvaluator& batch_;
  std::vector<Repetition> reps_;
  RunDirectory* const directory_;
  ProgressLine& progress_;
  const RunTotals& totals_;
  const SchedulerOptions options_;

  std::atomic<long> session_evaluations_{0};
  std::atomic<int> stop_cause_{static_cast<int>(RunStatus::kComplete)};

  std::mutex mutex_;
  std::vector<RepetitionCheckpoint> snapshots_;
  std::vector<bool> finished_;
  int flushed_ = 0;  ///< repetitions whose rows are in log.csv
  std::exception_ptr error_;
};

}  // namespace safeprio::engine
