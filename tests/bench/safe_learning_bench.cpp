// The safe-exploration methods' own cost per candidate (the GPs, the
// Lipschitz estimate, the projection and the update: ask() + tell() divided
// by the candidates), beside the cost of one RB1 rollout, the thing it
// screens. The problem has RB1's sizes (n = 15 parameters, its constraint
// count) with smooth synthetic constraint values, so that the method's archive
// and GP window fill as in a run; the timed iterations are those of a run
// between `Arg` evaluations and the budget 300. Run: build/bin/safe_learning_bench.
#include "safeprio/engine/batch/batch_evaluator.hpp"
#include "safeprio/engine/experiment/experiment.hpp"
#include "safeprio/optimize/optimizer.hpp"

#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>

namespace {

using namespace safeprio;

const engine::ScenarioModel& rb1() {
  static const engine::ScenarioModel model(engine::load_scenario(SAFEPRIO_SOURCE_DIR "/assets/scenarios/rb1.yaml"));
  return model;
}

// Constraint j: a smooth function of the parameters with a margin at the start.
void evaluate(const Eigen::VectorXd& x, int m, optimize::Evaluation& e) {
  e.g.resize(static_cast<std::size_t>(m));
  for (int j = 0; j < m; ++j) {
    const int i = j % static_cast<int>(x.size());
    e.g[static_cast<std::size_t>(j)] = 0.05 * std::sin(0.3 * x[i] + j) + 0.02 * (x[i] - 3.0) - 0.3;
  }
  e.f = (x.array() - 5.0).square().sum();
  e.objective_evaluated = true;
}

void per_candidate(benchmark::State& state, const char* algo, const char* options) {
  const engine::ScenarioModel& model = rb1();
  const int m = model.constraint_count();
  optimize::OptimizerSettings s = engine::optimizer_settings(model.scenario(), m);
  s.max_evaluations = 300;
  s.options = nlohmann::json::parse(options);
  const long warm = state.range(0);
  long candidates = 0;
  std::vector<optimize::Evaluation> es;
  for (auto _ : state) {
    state.PauseTiming();
    auto optimizer = optimize::make_optimizer(algo, s);
    long done = 0;
    while (done < warm && optimizer->stop().empty()) {
      const auto xs = optimizer->ask();
      es.resize(xs.size());
      for (std::size_t k = 0; k < xs.size(); ++k) evaluate(xs[k], m, es[k]);
      optimizer->tell(xs, es);
      done += static_cast<long>(xs.size());
    }
    state.ResumeTiming();
    while (optimizer->stop().empty()) {
      const auto xs = optimizer->ask();
      state.PauseTiming();
      es.resize(xs.size());
      for (std::size_t k = 0; k < xs.size(); ++k) evaluate(xs[k], m, es[k]);
      state.ResumeTiming();
      optimizer->tell(xs, es);
      candidates += static_cast<long>(xs.size());
    }
  }
  state.counters["per_candidate"] =
      benchmark::Counter(static_cast<double>(candidates), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["constraints"] = m;
}

BENCHMARK_CAPTURE(per_candidate, safe_trust, "safe-trust", "{}")->Arg(0)->Arg(150)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(per_candidate, safe_trust_lipschitz_only, "safe-trust", R"({"gp_bound": 0, "select": 1})")
    ->Arg(0)
    ->Arg(150)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(per_candidate, safe_trust_directional, "safe-trust", R"({"directional": 1, "gp_bound": 0, "select": 1})")
    ->Arg(0)
    ->Arg(150)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(per_candidate, safe_cmaes, "safe-cmaes", "{}")->Arg(0)->Arg(150)->Unit(benchmark::kMillisecond);

// One RB1 rollout from its start (what each candidate costs to evaluate).
void BM_Rb1Rollout(benchmark::State& state) {
  engine::Rollout rollout(rb1());
  const Eigen::VectorXd start = rb1().scenario().optimizer.start;
  for (auto _ : state) benchmark::DoNotOptimize(rollout.run(start).fitness);
}
BENCHMARK(BM_Rb1Rollout)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
