// Batches of rollouts across threads (oneTBB) and, optionally, remote slots.
#pragma once

#include "safeprio/engine/batch/remote_evaluator.hpp"
#include "safeprio/engine/batch/rollout_problem.hpp"

#include <atomic>
#include <functional>
#include <memory>
#include <stdexcept>
#include <vector>

namespace safeprio::engine {

/// The most threads an evaluator runs: 4 per hardware thread (more only
/// cost memory; oneTBB fails on arenas of tens of thousands).
int max_thread_count();
/// `threads` capped at max_thread_count(), or the hardware concurrency (at
/// least 1) when threads < 1.
int resolve_thread_count(int threads);

/// BatchEvaluator::evaluate stopped by its `cancel` flag before every
/// candidate was evaluated.
class EvaluationCancelled : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Evaluates a batch of candidates on a fixed number of threads (oneTBB),
/// and optionally on remote worker slots as well. Results are in candidate
/// order and identical for any thread count and any remote schedule.
class BatchEvaluator {
 public:
  /// Borrows `problem` and `remote` (when given), which must outlive the
  /// evaluator. threads < 1 selects the hardware concurrency. With `remote`,
  /// batches are shared between this process's threads and the remote slots,
  /// and remote steps count in problem.simulated_steps().
  BatchEvaluator(const RolloutProblem& problem, int threads, const RemoteEvaluator* remote = nullptr);
  ~BatchEvaluator();
  BatchEvaluator(const BatchEvaluator&) = delete;
  BatchEvaluator& operator=(const BatchEvaluator&) = delete;

  /// Threads of this process.
  int threads() const { return threads_; }
  /// Evaluations that can run at once: threads() plus the remote slots. The
  /// experiment runs this many repetitions concurrently, so that batches of
  /// one candidate still keep every slot busy.
  int concurrency() const;
  /// The candidates' evaluations, in candidate order. `cancel` (local
  /// threads only): once it reads true, no further candidate starts, the
  /// running ones finish and EvaluationCancelled is thrown, so a caller
  /// stops within about one candidate's time.
  std::vector<optimize::Evaluation> evaluate(const std::vector<Eigen::VectorXd>& candidates,
                                             optimize::EvaluationMode mode,
                                             const std::atomic<bool>* cancel = nullptr) const;
  /// Runs `work` inside this evaluator's thread arena, so that parallel work it
  /// starts (e.g. repetitions, each calling evaluate()) shares the same
  /// `threads()` threads instead of oversubscribing the machine. With remote
  /// slots the arena has concurrency() threads, most of them waiting for
  /// remote results; evaluate() still runs at most threads() evaluations here.
  void execute(const std::function<void()>& work) const;

 private:
  std::vector<optimize::Evaluation> evaluate_shared(const std::vector<Eigen::VectorXd>& candidates,
                                                    optimize::EvaluationMode mode) const;
  /// A robust problem with remote slots: the work units are (candidate,
  /// rollout k), so that even one candidate's rollouts spread over the slots.
  std::vector<optimize::Evaluation> evaluate_rollouts_shared(const std::vector<Eigen::VectorXd>& candidates,
                                                             optimize::EvaluationMode mode) const;
  /// Runs `items` (one batch, `pending` of them unfinished) on this
  /// process's threads and the remote slots; rethrows an item's error.
  void run_shared(std::vector<CandidateQueue::Item>& items, int& pending) const;

  const RolloutProblem& problem_;
  const int threads_;
  const RemoteEvaluator* const remote_;
  struct Arena;  // the oneTBB arena, kept out of this header
  const std::unique_ptr<Arena> arena_;
};

}  // namespace safeprio::engine
