// Candidates waiting for an evaluation slot, local or remote.
#pragma once

#include "safeprio/engine/rollout/rollout.hpp"
#include "safeprio/optimize/problem.hpp"

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <vector>

namespace safeprio::engine {

/// Work waiting for an evaluation slot, shared by the threads of a
/// BatchEvaluator (local slots) and a remote side (remote_evaluator.hpp).
/// An item is a whole candidate's evaluation, or (robust problems) one
/// rollout k of a candidate. Any slot may take any item: its result depends
/// only on the candidate, the mode and k, so results do not depend on the
/// schedule. Thread-safe.
class CandidateQueue {
 public:
  struct Item {
    const Eigen::VectorXd* x = nullptr;
    optimize::EvaluationMode mode = optimize::EvaluationMode::kFull;
    optimize::Evaluation* out = nullptr;
    /// Control steps a remote slot simulated for it (a worker rank reports a
    /// whole message's steps on its first item: only the sum matters).
    long remote_steps = 0;
    std::exception_ptr error;       ///< why it could not be evaluated
    int* pending = nullptr;         ///< its batch's count of unfinished items
    /// −1: evaluate the candidate into `out`; k ≥ 0: run its rollout k
    /// (RolloutProblem::rollout with the mode's options) into `result`.
    int rollout = -1;
    RolloutResult* result = nullptr;
  };

  // The remote side.
  /// Moves up to `max` waiting items (oldest first) into `items`, returns how many.
  std::size_t take(std::vector<Item*>& items, std::size_t max);
  /// Blocks until an item waits or close() was called.
  void wait_for_work();
  /// The taken items are done: their `out` (or `error`) and steps are stored.
  void finish(const std::vector<Item*>& items);
  void close();
  bool closed() const;

  // The local side (BatchEvaluator).
  void push(std::vector<Item>& items);
  /// Evaluates waiting items with `run` while fewer than `local_slots` local
  /// evaluations run, preferring the batch of `pending`; returns when the
  /// batch is done, or (wait = false) when there is nothing to take.
  void work(const int& pending, int local_slots, const std::function<void(Item&)>& run, bool wait);

 private:
  mutable std::mutex mutex_;
  std::condition_variable changed_;  ///< an item finished or arrived
  std::condition_variable remote_;   ///< an item arrived or the queue closed
  std::deque<Item*> waiting_;
  int local_busy_ = 0;
  bool closed_ = false;
};

}  // namespace safeprio::engine
