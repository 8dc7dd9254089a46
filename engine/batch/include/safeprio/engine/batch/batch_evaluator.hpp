// Rollouts as an optimize::Problem, and batches of them across threads.
//
// Sign convention: the robot maximizes φ, optimize/ minimizes f. The flip
// happens in exactly one place, objective_from_fitness (and its inverse for
// reporting), used by RolloutProblem::evaluate.
#pragma once

#include "safeprio/engine/rollout/rollout.hpp"
#include "safeprio/optimize/problem.hpp"

#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <vector>

namespace safeprio::engine {

/// f = −φ, the optimizer's objective for a fitness.
inline double objective_from_fitness(double fitness) { return -fitness; }
/// φ = −f, the fitness for an optimizer objective.
inline double fitness_from_objective(double objective) { return -objective; }

/// The scenario's rollout as a constrained problem: minimize −φ(π) subject
/// to g(π) ≤ 0 in the priority box. evaluate() is thread-safe: each call
/// borrows a Rollout worker from a pool (created on demand, one per
/// concurrent caller, reused afterwards). A rollout is fully reset, so the
/// result does not depend on which worker ran it.
class RolloutProblem final : public optimize::Problem {
 public:
  explicit RolloutProblem(std::shared_ptr<const ScenarioModel> model);
  ~RolloutProblem() override;

  std::string name() const override { return model_->scenario().name; }
  int dimension() const override { return model_->scenario().parameter_count(); }
  int constraint_count() const override { return model_->constraint_count(); }
  optimize::Bounds bounds() const override { return model_->scenario().bounds(); }
  std::optional<Eigen::VectorXd> published_start() const override { return model_->scenario().optimizer.start; }

  /// kConstraintsFirst with episode.stop_at_first_violation stops the rollout
  /// at the first violated sample. A diverged rollout is an infeasible
  /// evaluation with its status set.
  optimize::Evaluation evaluate(const Eigen::VectorXd& x, optimize::EvaluationMode mode) const override;
  /// Full rollout (optionally recorded), for reports and replays.
  RolloutResult rollout(const Eigen::VectorXd& x, const RolloutOptions& options) const;

  const ScenarioModel& model() const { return *model_; }
  /// Control steps simulated by all evaluate() calls so far, including those
  /// other processes simulated for this problem (add_simulated_steps).
  long simulated_steps() const;
  /// Counts steps that another process (an MPI worker rank) simulated for
  /// evaluations of this problem.
  void add_simulated_steps(long steps) const;

 private:
  std::unique_ptr<Rollout> acquire() const;
  void release(std::unique_ptr<Rollout> worker) const;

  std::shared_ptr<const ScenarioModel> model_;
  mutable std::mutex mutex_;
  mutable std::vector<std::unique_ptr<Rollout>> idle_;
  mutable long simulated_steps_ = 0;
};

/// Candidates waiting for an evaluation slot, shared by the threads of a
/// BatchEvaluator (local slots) and a remote side (engine/batch/mpi_cluster.hpp).
/// Any slot may take any candidate: an evaluation depends only on the
/// candidate and the mode, so results do not depend on the schedule.
/// Thread-safe.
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

/// Evaluation capacity in other processes (engine/batch/mpi_cluster.hpp). A remote
/// evaluation must equal problem.evaluate(x, mode) bit for bit, which holds
/// when the other side evaluates the same scenario with the same build.
class RemoteEvaluator {
 public:
  virtual ~RemoteEvaluator() = default;
  /// Evaluations that can run at once on the remote side.
  virtual int concurrency() const = 0;
  /// The queue the remote side takes candidates from.
  virtual CandidateQueue& queue() const = 0;
};

/// Evaluates a batch of candidates on a fixed number of threads (oneTBB),
/// and optionally on remote worker slots as well. Results are in candidate
/// order and identical for any thread count and any remote schedule.
class BatchEvaluator {
 public:
  /// threads < 1 selects the hardware concurrency.
  BatchEvaluator(const optimize::Problem& problem, int threads);
  /// With `remote`, batches are shared between this process's threads and the
  /// remote slots, and remote steps count in problem.simulated_steps().
  BatchEvaluator(const RolloutProblem& problem, int threads, const RemoteEvaluator* remote);
  ~BatchEvaluator();
  BatchEvaluator(const BatchEvaluator&) = delete;
  BatchEvaluator& operator=(const BatchEvaluator&) = delete;

  /// Threads of this process.
  int threads() const { return threads_; }
  /// Evaluations that can run at once: threads() plus the remote slots. The
  /// experiment runs this many repetitions concurrently, so that batches of
  /// one candidate still keep every slot busy.
  int concurrency() const;
  std::vector<optimize::Evaluation> evaluate(const std::vector<Eigen::VectorXd>& candidates,
                                             optimize::EvaluationMode mode) const;
  /// Runs `work` inside this evaluator's thread arena, so that parallel work it
  /// starts (e.g. repetitions, each calling evaluate()) shares the same
  /// `threads()` threads instead of oversubscribing the machine. With remote
  /// slots the arena has concurrency() threads, most of them waiting for
  /// remote results; evaluate() still runs at most threads() evaluations here.
  void execute(const std::function<void()>& work) const;

 private:
  std::vector<optimize::Evaluation> evaluate_shared(const std::vector<Eigen::VectorXd>& candidates,
                                                    optimize::EvaluationMode mode) const;

  const optimize::Problem& problem_;
  const RolloutProblem* rollout_problem_ = nullptr;  ///< set with a remote side
  int threads_;
  const RemoteEvaluator* remote_ = nullptr;
  struct Arena;  // the oneTBB arena, kept out of this header
  std::unique_ptr<Arena> arena_;
};

}  // namespace safeprio::engine
