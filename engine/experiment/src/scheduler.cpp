#include "scheduler.hpp"

#include "log_csv.hpp"
#include "safeprio/optimize/fork_join.hpp"

#include <oneapi/tbb/task_arena.h>
#include <oneapi/tbb/task_group.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>

namespace safeprio::engine {

RepetitionScheduler::RepetitionScheduler(const Scenario& scenario, const BatchEvaluator& batch,
                                         std::vector<Repetition> reps, std::vector<RepetitionCheckpoint> snapshots,
                                         RunDirectory* directory, ProgressLine& progress, const RunTotals& totals,
                                         SchedulerOptions options)
    : scenario_(scenario),
      batch_(batch),
      reps_(std::move(reps)),
      directory_(directory),
      progress_(progress),
      totals_(totals),
      options_(options),
      snapshots_(std::move(snapshots)),
      finished_(reps_.size(), false) {
  if (snapshots_.size() != reps_.size())
    throw std::logic_error("RepetitionScheduler: one snapshot per repetition expected");
  for (const Repetition& r : reps_) {
    if (!snapshots_[static_cast<std::size_t>(r.rep)].started()) continue;
    finished_[static_cast<std::size_t>(r.rep)] = r.finished();
    progress_.restored(r.rep, r.tracker.evaluations, r.tracker.best_feasible, r.finished());
  }
  // Repetitions that finished after an unfinished one in an earlier session.
  std::lock_guard lock(mutex_);
  flush_finished_locked();
}

bool RepetitionScheduler::stop_requested() {
  if (options_.interrupt && options_.interrupt->load() != 0) request_stop(RunStatus::kInterrupted);
  // One stat() per iteration boundary: nothing beside a batch of rollouts.
  std::error_code error;
  if (!options_.stop_file.empty() && std::filesystem::exists(options_.stop_file, error))
    request_stop(RunStatus::kStopRequested);
  return stop_cause_.load() != static_cast<int>(RunStatus::kComplete);
}

void RepetitionScheduler::request_stop(RunStatus cause) {
  int none = static_cast<int>(RunStatus::kComplete);
  stop_cause_.compare_exchange_strong(none, static_cast<int>(cause));
}

void RepetitionScheduler::run_repetition(Repetition& r) {
  r.running_since = Clock::now();
  const optimize::EvaluationMode mode = r.optimizer->evaluation_mode();
  const int n = scenario_.parameter_count();
  progress_.started(r.rep);
  while (r.optimizer->stop().empty() && !stop_requested()) {
    const std::vector<Eigen::VectorXd> candidates = r.optimizer->ask();
    std::vector<optimize::Evaluation> evaluations;
    // Isolated, so that a thread waiting for this batch does not pick up
    // another repetition's whole loop meanwhile (this one would wait for it).
    tbb::this_task_arena::isolate([&] { evaluations = batch_.evaluate(candidates, mode); });
    try {
      r.optimizer->tell(candidates, evaluations);
    } catch (const std::invalid_argument& e) {
      throw ScenarioError(scenario_.error_prefix("optimizer.start") + e.what());
    }
    count_evaluations(r.tracker, evaluations);
    if (directory_) r.rows += log_row(r.rep, n, r.tracker, *r.optimizer, evaluations);
    ++r.tracker.iteration;

    const long done = static_cast<long>(evaluations.size());
    r.evaluations_since_snapshot += done;
    const long session = session_evaluations_.fetch_add(done) + done;
    if (options_.stop_after > 0 && session >= options_.stop_after) request_stop(RunStatus::kStopped);
    const bool periodic = directory_ && options_.checkpoint_every > 0 &&
                          r.evaluations_since_snapshot >= options_.checkpoint_every && r.optimizer->stop().empty();
    if (periodic) {
      nlohmann::json state = r.optimizer->state();
      std::lock_guard lock(mutex_);
      snapshot_locked(r, std::move(state));
      checkpoint_locked();
    }
    progress_.iteration(r.rep, r.tracker.evaluations, r.tracker.best_feasible, diagnostic(*r.optimizer, "sigma"),
                        evaluations.back().violated_count());
  }
}

void RepetitionScheduler::snapshot_locked(Repetition& r, nlohmann::json state) {
  RepetitionCheckpoint& snapshot = snapshots_[static_cast<std::size_t>(r.rep)];
  snapshot.optimizer_state = std::move(state);
  snapshot.tracker = r.tracker;
  snapshot.log_rows += r.rows;
  snapshot.wall_s = r.wall_before_s + seconds_since(r.running_since);
  r.rows.clear();
  r.evaluations_since_snapshot = 0;
}

// log.csv gets whole repetitions in order, so its bytes do not depend on
// which repetition finishes first.
void RepetitionScheduler::flush_finished_locked() {
  if (!directory_) return;
  const int count = static_cast<int>(finished_.size());
  for (; flushed_ < count && finished_[static_cast<std::size_t>(flushed_)]; ++flushed_) {
    std::string& rows = snapshots_[static_cast<std::size_t>(flushed_)].log_rows;
    directory_->append_log(rows);
    rows.clear();
  }
}

void RepetitionScheduler::checkpoint_locked() {
  Checkpoint c;
  c.simulated_steps = totals_.simulated_steps();
  c.wall_s = totals_.wall_s();
  c.resumes = totals_.resumes;
  c.repetitions = snapshots_;
  directory_->write_checkpoint(std::move(c));
}

RunStatus RepetitionScheduler::run() {
  std::vector<int> queue;
  for (const auto& r : reps_)
    if (!r.finished()) queue.push_back(r.rep);
  std::atomic<std::size_t> next{0};
  auto runner = [&] {
    for (std::size_t k; !stop_requested() && (k = next.fetch_add(1)) < queue.size();) {
      Repetition& r = reps_[static_cast<std::size_t>(queue[k])];
      try {
        run_repetition(r);
        progress_.stopped(r.rep, r.finished());
        nlohmann::json state = r.optimizer->state();
        std::lock_guard lock(mutex_);
        snapshot_locked(r, std::move(state));
        if (r.finished()) {
          finished_[static_cast<std::size_t>(r.rep)] = true;
          flush_finished_locked();
          if (directory_ && options_.checkpoint_every > 0) checkpoint_locked();
        }
      } catch (...) {
        // Kept for run() to rethrow; the stop request only ends the other loops.
        std::lock_guard lock(mutex_);
        if (!error_) error_ = std::current_exception();
        request_stop(RunStatus::kInterrupted);
        return;
      }
    }
  };
  // Repetitions are taken in order, so log.csv can be written early; each
  // one's candidates share the same threads (nested parallelism).
  // With remote slots, enough repetitions run to keep them busy too.
  const int runners =
      static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(batch_.concurrency()), queue.size()));
  if (runners <= 1) {
    runner();
  } else {
    optimize::ForkJoin edges;
    batch_.execute(edges.task([&] {
      tbb::task_group group;
      for (int i = 0; i < runners; ++i) group.run(edges.task(runner));
      group.wait();
    }));
    edges.join();
  }
  if (error_) std::rethrow_exception(error_);
  progress_.finish();

  const bool complete = std::all_of(reps_.begin(), reps_.end(), [](const Repetition& r) { return r.finished(); });
  if (complete) return RunStatus::kComplete;
  std::lock_guard lock(mutex_);
  if (directory_) checkpoint_locked();
  return static_cast<RunStatus>(stop_cause_.load());
}

}  // namespace safeprio::engine
