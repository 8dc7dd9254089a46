// Cost of sending a batch to an MPI worker rank and getting its results back
// (docs/MPI.md). Rollouts are RB1 cut to 10 control steps, so the round trip
// is mostly messaging; BM_LocalBatch is the same work without MPI and the
// difference of the two is the communication overhead per batch.
// Run: mpirun -n 2 build/bin/mpi_bench (rank 1 serves; only rank 0 prints).
// Without mpirun (or without MPI in the build) only BM_LocalBatch runs.
#include "safeprio/engine/batch/mpi_cluster.hpp"

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>

namespace {

using namespace safeprio;

std::shared_ptr<const engine::ScenarioModel> short_rb1() {
  static const auto model = [] {
    const std::string dir = SAFEPRIO_SOURCE_DIR "/assets/scenarios";
    std::ifstream in(dir + "/rb1.yaml");
    std::stringstream text;
    text << in.rdbuf();
    std::string yaml = text.str();
    const std::string from = "duration: 20";
    yaml.replace(yaml.find(from), from.size(), "duration: 0.01");
    return std::make_shared<const engine::ScenarioModel>(engine::parse_scenario(yaml, "rb1_10_steps.yaml", dir));
  }();
  return model;
}

engine::MpiDispatcher* g_dispatcher = nullptr;

std::vector<Eigen::VectorXd> batch(int size) {
  return std::vector<Eigen::VectorXd>(static_cast<std::size_t>(size), short_rb1()->scenario().optimizer.start);
}

void BM_LocalBatch(benchmark::State& state) {
  const engine::RolloutProblem problem(*short_rb1());
  const auto candidates = batch(static_cast<int>(state.range(0)));
  for (auto _ : state)
    for (const auto& x : candidates) benchmark::DoNotOptimize(problem.evaluate(x, optimize::EvaluationMode::kFull));
  state.counters["per_batch"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// Rank 0 takes no candidate itself (no local slot): every batch goes to rank 1.
void BM_RemoteBatch(benchmark::State& state) {
  if (!g_dispatcher) {
    state.SkipWithError("needs mpirun -n 2 (and MPI in the build)");
    return;
  }
  const auto candidates = batch(static_cast<int>(state.range(0)));
  std::vector<optimize::Evaluation> out(candidates.size());
  std::vector<engine::CandidateQueue::Item> items(candidates.size());
  const auto run = [](engine::CandidateQueue::Item&) {};
  for (auto _ : state) {
    int pending = static_cast<int>(candidates.size());
    for (std::size_t i = 0; i < candidates.size(); ++i)
      items[i] = {&candidates[i], optimize::EvaluationMode::kFull, &out[i], 0, nullptr, &pending};
    g_dispatcher->queue().push(items);
    g_dispatcher->queue().work(pending, 0, run, true);
    benchmark::DoNotOptimize(out.back().f);
  }
  state.counters["per_batch"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

BENCHMARK(BM_LocalBatch)->Arg(1)->Arg(8)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RemoteBatch)->Arg(1)->Arg(8)->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  const bool under_mpirun = std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE");
  std::optional<engine::MpiSession> session;
  if (under_mpirun && engine::mpi_built()) session.emplace();
  if (session && session->rank() != 0) {
    const engine::RolloutProblem problem(*short_rb1());
    return engine::serve_batches(*session, problem, 1);
  }
  std::optional<engine::MpiDispatcher> dispatcher;
  if (session && session->size() > 1) {
    dispatcher.emplace(*session, std::vector<int>(static_cast<std::size_t>(session->size()), 1),
                       short_rb1()->scenario().parameter_count());
    g_dispatcher = &*dispatcher;
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  if (dispatcher) dispatcher->finish(0);
  return 0;
}
