#include "safeprio/engine/batch/batch_evaluator.hpp"
#include "safeprio/optimize/fork_join.hpp"

#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <optional>
#include <thread>

namespace safeprio::engine {

struct BatchEvaluator::Arena {
  Arena(int threads, int concurrency)
      : limit(concurrency > threads ? std::make_optional<tbb::global_control>(
                                          tbb::global_control::max_allowed_parallelism,
                                          static_cast<std::size_t>(concurrency))
                                    : std::nullopt),
        arena(concurrency) {}
  // With remote slots, more repetitions run than this process has threads:
  // most of them wait for remote results, and the local evaluations are
  // still capped at `threads` by the queue's local slots.
  std::optional<tbb::global_control> limit;
  tbb::task_arena arena;
};

int max_thread_count() { return 4 * static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

int resolve_thread_count(int threads) {
  return threads >= 1 ? std::min(threads, max_thread_count())
                      : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

BatchEvaluator::BatchEvaluator(const RolloutProblem& problem, int threads, const RemoteEvaluator* remote)
    : problem_(problem),
      threads_(resolve_thread_count(threads)),
      remote_(remote),
      arena_(std::make_unique<Arena>(threads_, threads_ + (remote ? remote->concurrency() : 0))) {}

BatchEvaluator::~BatchEvaluator() = default;

int BatchEvaluator::concurrency() const { return threads_ + (remote_ ? remote_->concurrency() : 0); }

std::vector<optimize::Evaluation> BatchEvaluator::evaluate(const std::vector<Eigen::VectorXd>& candidates,
                                                           optimize::EvaluationMode mode,
                                                           const std::atomic<bool>* cancel) const {
  if (remote_ && remote_->concurrency() > 0) return evaluate_shared(candidates, mode);
  std::vector<optimize::Evaluation> out(candidates.size());
  std::atomic<bool> skipped{false};
  const auto one = [&](std::size_t i) {
    if (cancel != nullptr && cancel->load(std::memory_order_relaxed)) {
      skipped.store(true, std::memory_order_relaxed);
      return;
    }
    out[i] = problem_.evaluate(candidates[i], mode);
  };
  if (threads_ == 1 || candidates.size() == 1) {
    // Inside the arena all the same: a robust problem's rollouts run in
    // parallel in it, on this evaluator's threads and no more.
    optimize::ForkJoin edges;
    arena_->arena.execute(edges.task([&] {
      for (std::size_t i = 0; i < candidates.size(); ++i) one(i);
    }));
    edges.join();
  } else {
    optimize::ForkJoin edges;
    arena_->arena.execute(edges.task([&] { tbb::parallel_for(std::size_t{0}, candidates.size(), edges.task(one)); }));
    edges.join();
  }
  if (skipped.load()) throw EvaluationCancelled("evaluation cancelled");
  return out;
}

std::vector<optimize::Evaluation> BatchEvaluator::evaluate_shared(const std::vector<Eigen::VectorXd>& candidates,
                                                                  optimize::EvaluationMode mode) const {
  if (problem_.robust()) return evaluate_rollouts_shared(candidates, mode);
  std::vector<optimize::Evaluation> out(candidates.size());
  int pending = static_cast<int>(candidates.size());
  std::vector<CandidateQueue::Item> items(candidates.size());
  for (std::size_t i = 0; i < candidates.size(); ++i) items[i] = {&candidates[i], mode, &out[i], 0, nullptr, &pending};
  run_shared(items, pending);
  return out;
}

// The chunked early stop of RolloutProblem::evaluate, in rounds over the
// batch: round r runs chunk r of every candidate whose earlier chunks did not
// end its evaluation. Which rollouts run depends on each candidate alone, and
// the aggregation sees them in rollout order, so the evaluations equal
// problem.evaluate()'s bit for bit, whoever ran each rollout.
std::vector<optimize::Evaluation> BatchEvaluator::evaluate_rollouts_shared(
    const std::vector<Eigen::VectorXd>& candidates, optimize::EvaluationMode mode) const {
  const std::size_t n = candidates.size();
  const int k_count = problem_.rollouts();
  const int chunk = problem_.rollout_chunk(mode);
  std::vector<std::vector<RolloutResult>> results(n);
  std::vector<int> done(n, 0);
  std::vector<bool> ended(n, false);
  std::vector<CandidateQueue::Item> items;
  for (;;) {
    items.clear();
    int pending = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (ended[i] || done[i] >= k_count) continue;
      const int end = std::min(k_count, done[i] + chunk);
      results[i].resize(static_cast<std::size_t>(end));
      for (int k = done[i]; k < end; ++k)
        items.push_back({&candidates[i], mode, nullptr, 0, nullptr, &pending, k, &results[i][static_cast<std::size_t>(k)]});
    }
    if (items.empty()) break;
    pending = static_cast<int>(items.size());
    run_shared(items, pending);
    for (std::size_t i = 0; i < n; ++i) {
      if (ended[i] || done[i] >= k_count) continue;
      const int end = static_cast<int>(results[i].size());
      ended[i] = problem_.chunk_ends(results[i], done[i], end, mode);
      done[i] = end;
    }
  }
  std::vector<optimize::Evaluation> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = problem_.aggregate(results[i], mode);
  return out;
}

void BatchEvaluator::run_shared(std::vector<CandidateQueue::Item>& items, int& pending) const {
  // Extra local lanes for a wide batch; the calling thread is the last lane
  // and also waits for the items that went to remote slots. Counted before
  // the push: from then on `pending` belongs to the queue's lock (remote
  // slots finish items at once; TSan found the unlocked read).
  const int lanes = std::min(threads_, pending) - 1;
  CandidateQueue& queue = remote_->queue();
  queue.push(items);
  const auto run = [this](CandidateQueue::Item& item) {
    if (item.rollout < 0)
      *item.out = problem_.evaluate(*item.x, item.mode);
    else
      *item.result = problem_.rollout(item.rollout, *item.x, problem_.rollout_options(item.mode));
  };
  optimize::ForkJoin edges;
  arena_->arena.execute(edges.task([&] {
    if (lanes > 0) tbb::parallel_for(0, lanes, edges.task([&](int) { queue.work(pending, threads_, run, false); }));
    queue.work(pending, threads_, run, true);
  }));
  edges.join();
  long remote_steps = 0;
  for (const auto& item : items) {
    if (item.error) std::rethrow_exception(item.error);
    remote_steps += item.remote_steps;
  }
  problem_.add_simulated_steps(remote_steps);
}

void BatchEvaluator::execute(const std::function<void()>& work) const { arena_->arena.execute(work); }

}  // namespace safeprio::engine
