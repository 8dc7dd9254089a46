// The batch evaluator's time for given points, the reference of the Python
// package's overhead benchmark (python/bench/overhead.py): one batch of the
// rows of SAFEPRIO_BENCH_POINTS (a CSV of parameter vectors, no header) on
// SAFEPRIO_BENCH_SCENARIO (a scenario file), evaluated in full at 1 and 2
// threads; wall time and the process's CPU time (all threads) per batch.
// Without SAFEPRIO_BENCH_POINTS the benchmark is skipped.
#include "safeprio/engine/batch/batch_evaluator.hpp"

#include <benchmark/benchmark.h>

#include <sys/resource.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace {

using namespace safeprio;

// CPU time of the whole process (every thread), s.
double process_cpu_s() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const auto s = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  return s(usage.ru_utime) + s(usage.ru_stime);
}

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
  const double cpu_before = process_cpu_s();
  for (auto _ : state) benchmark::DoNotOptimize(batch.evaluate(xs, optimize::EvaluationMode::kFull));
  state.counters["points"] = static_cast<double>(xs.size());
  // Every thread's CPU time per batch: less sensitive than wall time to a
  // machine shared with other work.
  state.counters["process_cpu_s"] = (process_cpu_s() - cpu_before) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_BatchPoints)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
