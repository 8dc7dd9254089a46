// The batch evaluator's remote path without MPI: a remote side made of
// threads in this process (each with its own RolloutProblem, as a worker
// rank has) takes candidates from the CandidateQueue. Results, step counts
// and whole experiments must equal the purely local ones bit for bit, and a
// remote failure must reach the caller.
#include "safeprio/engine/batch/batch_evaluator.hpp"
#include "safeprio/engine/experiment/experiment.hpp"

#include "engine/batch/batch_test_support.hpp"
#include "engine/scenario_support.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <thread>

namespace safeprio::engine {
namespace {

std::shared_ptr<const ScenarioModel> short_rb1(const std::string& duration_s) {
  return std::make_shared<const ScenarioModel>(testing::parse_text(testing::short_rb("rb1", duration_s)));
}

// `slots` threads; each takes one candidate at a time and evaluates it with
// its own problem, reporting that problem's steps as the remote steps.
class ThreadRemote final : public RemoteEvaluator {
 public:
  ThreadRemote(std::shared_ptr<const ScenarioModel> model, int slots, bool fail = false) : fail_(fail) {
    for (int i = 0; i < slots; ++i) problems_.push_back(std::make_unique<RolloutProblem>(*model));
    for (int i = 0; i < slots; ++i) threads_.emplace_back([this, i] { serve(*problems_[static_cast<std::size_t>(i)]); });
  }
  ~ThreadRemote() override {
    queue_.close();
    for (auto& t : threads_) t.join();
  }
  int concurrency() const override { return static_cast<int>(threads_.size()); }
  CandidateQueue& queue() const override { return queue_; }
  long taken() const { return taken_.load(); }
  long rollouts() const { return rollouts_.load(); }

 private:
  void serve(const RolloutProblem& problem) {
    std::vector<CandidateQueue::Item*> items;
    for (;;) {
      items.clear();
      if (queue_.take(items, 1) == 0) {
        if (queue_.closed()) return;
        queue_.wait_for_work();
        continue;
      }
      CandidateQueue::Item& item = *items.front();
      const long before = problem.simulated_steps();
      if (fail_)
        item.error = std::make_exception_ptr(std::runtime_error("remote slot failed"));
      else if (item.rollout < 0)
        *item.out = problem.evaluate(*item.x, item.mode);
      else
        *item.result = problem.rollout(item.rollout, *item.x, problem.rollout_options(item.mode));
      if (item.rollout >= 0) ++rollouts_;
      item.remote_steps = problem.simulated_steps() - before;
      ++taken_;
      queue_.finish(items);
    }
  }

  bool fail_;
  mutable CandidateQueue queue_;
  std::vector<std::unique_ptr<RolloutProblem>> problems_;
  std::vector<std::thread> threads_;
  std::atomic<long> taken_{0};
  std::atomic<long> rollouts_{0};
};

std::vector<Eigen::VectorXd> random_candidates(const ScenarioModel& model, int count) {
  const auto& s = model.scenario();
  return testing::random_candidates(count, s.parameter_count(), s.priorities.lower, s.priorities.upper, 11);
}

void expect_bitwise_equal(const optimize::Evaluation& a, const optimize::Evaluation& b) {
  EXPECT_EQ(std::memcmp(&a.f, &b.f, sizeof(double)), 0) << a.f << " vs " << b.f;
  ASSERT_EQ(a.g.size(), b.g.size());
  EXPECT_EQ(std::memcmp(a.g.data(), b.g.data(), a.g.size() * sizeof(double)), 0);
  EXPECT_EQ(a.objective_evaluated, b.objective_evaluated);
  EXPECT_EQ(a.status, b.status);
}

TEST(RemoteBatch, SharedBatchesEqualLocalOnesAndCountEveryStep) {
  const auto model = short_rb1("0.3");
  const auto candidates = random_candidates(*model, 9);
  for (const auto mode : {optimize::EvaluationMode::kFull, optimize::EvaluationMode::kConstraintsFirst}) {
    const RolloutProblem local_problem(*model), shared_problem(*model);
    const auto expected = BatchEvaluator(local_problem, 1).evaluate(candidates, mode);
    const ThreadRemote remote(model, 2);
    const BatchEvaluator shared(shared_problem, 2, &remote);
    EXPECT_EQ(shared.threads(), 2);
    EXPECT_EQ(shared.concurrency(), 4);
    const auto got = shared.evaluate(candidates, mode);
    ASSERT_EQ(got.size(), expected.size());
    for (std::size_t i = 0; i < got.size(); ++i) expect_bitwise_equal(got[i], expected[i]);
    EXPECT_EQ(shared_problem.simulated_steps(), local_problem.simulated_steps());
    EXPECT_GT(local_problem.simulated_steps(), 0);
  }
}

// A robust problem's work units are single rollouts (candidate, k): even a
// batch of one candidate spreads over the local and the remote slots, with
// the evaluations (chunked early stop included) and step counts of the
// purely local evaluator bit for bit.
TEST(RemoteBatch, OneRobustCandidatesRolloutsSpreadOverLocalAndRemoteSlots) {
  const auto model = std::make_shared<const ScenarioModel>(testing::parse_text(testing::short_rb("rb1_robust", "0.3")));
  ASSERT_EQ(RolloutProblem(*model).rollouts(), 8);
  auto candidates = random_candidates(*model, 5);
  candidates.push_back(model->scenario().optimizer.start);  // feasible: all chunks run in constraints-first mode
  for (const auto mode : {optimize::EvaluationMode::kFull, optimize::EvaluationMode::kConstraintsFirst}) {
    SCOPED_TRACE(mode == optimize::EvaluationMode::kFull ? "full" : "constraints first");
    const RolloutProblem local_problem(*model), shared_problem(*model);
    const BatchEvaluator local(local_problem, 2);
    const ThreadRemote remote(model, 1);
    const BatchEvaluator shared(shared_problem, 1, &remote);
    for (const auto& x : candidates) {
      const auto expected = local.evaluate({x}, mode).front();
      const auto got = shared.evaluate({x}, mode).front();
      expect_bitwise_equal(got, expected);
    }
    const auto expected = local.evaluate(candidates, mode);
    const auto got = shared.evaluate(candidates, mode);
    for (std::size_t i = 0; i < got.size(); ++i) expect_bitwise_equal(got[i], expected[i]);
    EXPECT_EQ(shared_problem.simulated_steps(), local_problem.simulated_steps());
    EXPECT_EQ(remote.rollouts(), remote.taken()) << "only single rollouts travel";
    EXPECT_GT(remote.rollouts(), 0);
  }
}

TEST(RemoteBatch, ConcurrentCallersOfOneCandidateEachGetTheirOwnResult) {
  const auto model = short_rb1("0.2");
  const auto candidates = random_candidates(*model, 12);
  const RolloutProblem local_problem(*model), shared_problem(*model);
  const auto expected = BatchEvaluator(local_problem, 1).evaluate(candidates, optimize::EvaluationMode::kFull);
  const ThreadRemote remote(model, 2);
  const BatchEvaluator shared(shared_problem, 1, &remote);
  std::vector<optimize::Evaluation> got(candidates.size());
  std::vector<std::thread> callers;
  for (int c = 0; c < 3; ++c)
    callers.emplace_back([&, c] {
      for (std::size_t i = static_cast<std::size_t>(c); i < candidates.size(); i += 3)
        got[i] = shared.evaluate({candidates[i]}, optimize::EvaluationMode::kFull).front();
    });
  for (auto& t : callers) t.join();
  for (std::size_t i = 0; i < got.size(); ++i) expect_bitwise_equal(got[i], expected[i]);
  EXPECT_EQ(shared_problem.simulated_steps(), local_problem.simulated_steps());
  // Three callers and one local slot: the remote slots must have taken some.
  EXPECT_GT(remote.taken(), 0);
}

TEST(RemoteBatch, RemoteFailureReachesTheCaller) {
  const auto model = short_rb1("0.1");
  const RolloutProblem problem(*model);
  const ThreadRemote remote(model, 1, /*fail=*/true);
  const BatchEvaluator shared(problem, 1, &remote);
  const auto candidates = random_candidates(*model, 16);
  // Which slot takes what is up to the scheduler: a batch the remote slot
  // took nothing of must succeed, one it took part of must throw.
  bool thrown = false;
  for (int attempt = 0; attempt < 20 && !thrown; ++attempt) {
    const long taken_before = remote.taken();
    try {
      shared.evaluate(candidates, optimize::EvaluationMode::kFull);
      EXPECT_EQ(remote.taken(), taken_before);
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "remote slot failed");
      EXPECT_GT(remote.taken(), taken_before);
      thrown = true;
    }
  }
  EXPECT_TRUE(thrown);
}

TEST(RemoteBatch, ExperimentWithRemoteSlotsWritesTheSameResult) {
  Scenario s = testing::parse_text(testing::short_rb("rb1", "0.5"));
  s.optimizer.budget = 14;
  s.repetitions = 3;
  const auto model = std::make_shared<const ScenarioModel>(std::move(s));
  ExperimentOptions plain;
  plain.threads = 1;
  const ExperimentResult a = run_experiment(*model, plain);
  const ThreadRemote remote(model, 2);
  ExperimentOptions shared = plain;
  shared.remote = &remote;
  const ExperimentResult b = run_experiment(*model, shared);
  auto without_timing = [](nlohmann::json j) {
    j.erase("wall_s");
    j.erase("execution");
    return j.dump();
  };
  EXPECT_EQ(without_timing(b.json), without_timing(a.json));
  EXPECT_EQ(b.json["simulated_steps"], a.json["simulated_steps"]);
  EXPECT_EQ(b.json["execution"]["remote_slots"], 2);
  EXPECT_GT(remote.taken(), 0);
}

}  // namespace
}  // namespace safeprio::engine
