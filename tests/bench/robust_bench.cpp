// Speed of the robust evaluation (docs/ROBUSTNESS.md): one candidate of RB1
// (rb1_robust, K = 8 rollouts: the nominal one and 7 perturbed robots)
// evaluated by a BatchEvaluator on 1 and 2 threads — the (1+1) case, where
// only the K rollouts of the single candidate can run in parallel. The
// speedup is the ratio of the two real times. Run: build/bin/robust_bench.
#include "safeprio/engine/batch/batch_evaluator.hpp"

#include <benchmark/benchmark.h>

#include <memory>

namespace {

using namespace safeprio;

const engine::ScenarioModel& robust_rb1() {
  static const engine::ScenarioModel model(
      engine::load_scenario(SAFEPRIO_SOURCE_DIR "/assets/scenarios/rb1_robust.yaml"));
  return model;
}

// Full mode: all K rollouts always run (no early stop), so both thread
// counts do the same work.
void BM_RobustEvaluateRb1K8(benchmark::State& state) {
  const engine::ScenarioModel& model = robust_rb1();
  const engine::RolloutProblem problem(model);
  const engine::BatchEvaluator batch(problem, static_cast<int>(state.range(0)));
  const std::vector<Eigen::VectorXd> one = {model.scenario().optimizer.start};
  batch.evaluate(one, optimize::EvaluationMode::kFull);  // builds the K workers once
  for (auto _ : state) {
    const auto e = batch.evaluate(one, optimize::EvaluationMode::kFull);
    benchmark::DoNotOptimize(e.front().f);
  }
  state.counters["rollouts"] = problem.rollouts();
  state.counters["rollouts_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * problem.rollouts()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RobustEvaluateRb1K8)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

}  // namespace

