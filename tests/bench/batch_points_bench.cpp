// The batch evaluator's time for given points, the reference of the Python
// package's overhead benchmark (python/bench/overhead.py): one batch of the
// rows of SAFEPRIO_BENCH_POINTS (a CSV of parameter vectors, no header) on
// SAFEPRIO_BENCH_SCENARIO (a scenario file), evaluated in full at 1 and 2
// threads. Without SAFEPRIO_BENCH_POINTS the benchmark is skipped.
#include "safeprio/engine/batch/batch_evaluator.hpp"

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace {

using namespace safeprio;

std::vector<Eigen::VectorXd> read_points(const std::string& file) {
  std::ifstream in(file);
  std::vector<Eigen::VectorXd> out;
  for (std::string line; std::getline(in, line);) {
    std::vector<double> values;
    std::stringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) values.push_back(std::stod(cell));
    if (!values.empty()) out.push_back(Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size())));
  }
  return out;
}

void BM_BatchPoints(benchmark::State& state) {
  const char* points = std::getenv("SAFEPRIO_BENCH_POINTS");
  const char* scenario = std::getenv("SAFEPRIO_BENCH_SCENARIO");
  if (points == nullptr || scenario == nullptr) {
    state.SkipWithError("set SAFEPRIO_BENCH_POINTS and SAFEPRIO_BENCH_SCENARIO");
    return;
  }
  const engine::ScenarioModel model(engine::load_scenario(scenario));
  const engine::RolloutProblem problem(model);
  const engine::BatchEvaluator batch(problem, static_cast<int>(state.range(0)));
  const auto xs = read_points(points);
  batch.evaluate(xs, optimize::EvaluationMode::kFull);  // create the workers
  for (auto _ : state) benchmark::DoNotOptimize(batch.evaluate(xs, optimize::EvaluationMode::kFull));
  state.counters["points"] = static_cast<double>(xs.size());
}
BENCHMARK(BM_BatchPoints)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
