#include "safeprio/engine/batch/batch_evaluator.hpp"

#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <optional>
#include <thread>

namespace safeprio::engine {

RolloutProblem::RolloutProblem(std::shared_ptr<const ScenarioModel> model) : model_(std::move(model)) {}
RolloutProblem::~RolloutProblem() = default;

std::unique_ptr<Rollout> RolloutProblem::acquire() const {
  {
    std::lock_guard lock(mutex_);
    if (!idle_.empty()) {
      auto worker = std::move(idle_.back());
      idle_.pop_back();
      return worker;
    }
  }
  return std::make_unique<Rollout>(*model_);
}

void RolloutProblem::release(std::unique_ptr<Rollout> worker) const {
  std::lock_guard lock(mutex_);
  idle_.push_back(std::move(worker));
}

long RolloutProblem::simulated_steps() const {
  std::lock_guard lock(mutex_);
  return simulated_steps_;
}

void RolloutProblem::add_simulated_steps(long steps) const {
  std::lock_guard lock(mutex_);
  simulated_steps_ += steps;
}

RolloutResult RolloutProblem::rollout(const Eigen::VectorXd& x, const RolloutOptions& options) const {
  auto worker = acquire();
  RolloutResult result = worker->run(x, options);
  release(std::move(worker));
  return result;
}

optimize::Evaluation RolloutProblem::evaluate(const Eigen::VectorXd& x, optimize::EvaluationMode mode) const {
  RolloutOptions options;
  options.stop_at_first_violation =
      mode == optimize::EvaluationMode::kConstraintsFirst && model_->scenario().episode.stop_at_first_violation;
  const RolloutResult r = rollout(x, options);
  {
    std::lock_guard lock(mutex_);
    simulated_steps_ += r.steps;
  }
  optimize::Evaluation e;
  e.g = r.constraints;
  e.status = r.status;
  e.objective_evaluated = r.fitness_computed && !(mode == optimize::EvaluationMode::kConstraintsFirst && !r.feasible());
  e.f = e.objective_evaluated ? objective_from_fitness(r.fitness) : std::numeric_limits<double>::quiet_NaN();
  return e;
}

std::size_t CandidateQueue::take(std::vector<Item*>& items, std::size_t max) {
  std::lock_guard lock(mutex_);
  const std::size_t n = std::min(max, waiting_.size());
  items.insert(items.end(), waiting_.begin(), waiting_.begin() + static_cast<std::ptrdiff_t>(n));
  waiting_.erase(waiting_.begin(), waiting_.begin() + static_cast<std::ptrdiff_t>(n));
  return n;
}

void CandidateQueue::wait_for_work() {
  std::unique_lock lock(mutex_);
  remote_.wait(lock, [&] { return closed_ || !waiting_.empty(); });
}

void CandidateQueue::finish(const std::vector<Item*>& items) {
  {
    std::lock_guard lock(mutex_);
    for (Item* item : items) --*item->pending;
  }
  changed_.notify_all();
}

void CandidateQueue::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  remote_.notify_all();
}

bool CandidateQueue::closed() const {
  std::lock_guard lock(mutex_);
  return closed_;
}

void CandidateQueue::push(std::vector<Item>& items) {
  {
    std::lock_guard lock(mutex_);
    for (Item& item : items) waiting_.push_back(&item);
  }
  remote_.notify_all();
  changed_.notify_all();
}

void CandidateQueue::work(const int& pending, int local_slots, const std::function<void(Item&)>& run, bool wait) {
  std::unique_lock lock(mutex_);
  while (pending > 0) {
    if (local_busy_ < local_slots && !waiting_.empty()) {
      // Another batch's candidate keeps this slot busy while our own are away.
      auto it = std::find_if(waiting_.begin(), waiting_.end(), [&](const Item* i) { return i->pending == &pending; });
      if (it == waiting_.end()) it = waiting_.begin();
      Item* item = *it;
      waiting_.erase(it);
      ++local_busy_;
      lock.unlock();
      try {
        run(*item);
      } catch (...) {
        item->error = std::current_exception();
      }
      lock.lock();
      --local_busy_;
      --*item->pending;
      changed_.notify_all();
      continue;
    }
    if (!wait) return;
    changed_.wait(lock);
  }
}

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

namespace {
int resolve_threads(int threads) {
  return threads >= 1 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}
}  // namespace

BatchEvaluator::BatchEvaluator(const optimize::Problem& problem, int threads)
    : problem_(problem), threads_(resolve_threads(threads)), arena_(std::make_unique<Arena>(threads_, threads_)) {}

BatchEvaluator::BatchEvaluator(const RolloutProblem& problem, int threads, const RemoteEvaluator* remote)
    : problem_(problem),
      rollout_problem_(&problem),
      threads_(resolve_threads(threads)),
      remote_(remote),
      arena_(std::make_unique<Arena>(threads_, threads_ + (remote ? remote->concurrency() : 0))) {}

BatchEvaluator::~BatchEvaluator() = default;

int BatchEvaluator::concurrency() const { return threads_ + (remote_ ? remote_->concurrency() : 0); }

std::vector<optimize::Evaluation> BatchEvaluator::evaluate(const std::vector<Eigen::VectorXd>& candidates,
                                                           optimize::EvaluationMode mode) const {
  if (remote_ && remote_->concurrency() > 0) return evaluate_shared(candidates, mode);
  std::vector<optimize::Evaluation> out(candidates.size());
  if (threads_ == 1 || candidates.size() == 1) {
    for (std::size_t i = 0; i < candidates.size(); ++i) out[i] = problem_.evaluate(candidates[i], mode);
    return out;
  }
  arena_->arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, candidates.size(), [&](std::size_t i) { out[i] = problem_.evaluate(candidates[i], mode); });
  });
  return out;
}

std::vector<optimize::Evaluation> BatchEvaluator::evaluate_shared(const std::vector<Eigen::VectorXd>& candidates,
                                                                  optimize::EvaluationMode mode) const {
  std::vector<optimize::Evaluation> out(candidates.size());
  int pending = static_cast<int>(candidates.size());
  std::vector<CandidateQueue::Item> items(candidates.size());
  for (std::size_t i = 0; i < candidates.size(); ++i) items[i] = {&candidates[i], mode, &out[i], 0, nullptr, &pending};
  CandidateQueue& queue = remote_->queue();
  queue.push(items);
  const auto run = [this](CandidateQueue::Item& item) { *item.out = problem_.evaluate(*item.x, item.mode); };
  // Extra local lanes for a wide batch; the calling thread is the last lane
  // and also waits for the candidates that went to remote slots.
  const int lanes = std::min(threads_, pending) - 1;
  arena_->arena.execute([&] {
    if (lanes > 0) tbb::parallel_for(0, lanes, [&](int) { queue.work(pending, threads_, run, false); });
    queue.work(pending, threads_, run, true);
  });
  long remote_steps = 0;
  for (const auto& item : items) {
    if (item.error) std::rethrow_exception(item.error);
    remote_steps += item.remote_steps;
  }
  rollout_problem_->add_simulated_steps(remote_steps);
  return out;
}

void BatchEvaluator::execute(const std::function<void()>& work) const { arena_->arena.execute(work); }

}  // namespace safeprio::engine
