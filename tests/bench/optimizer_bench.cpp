// Cost of the optimizers themselves: one ask() + tell() + stop() per
// iteration (a generation of λ candidates for CMA-ES, one candidate for the
// (1+1)-CMA-ES), at n = 15 and 25 (the robot problems' sizes). The objective
// is a sphere with one linear constraint through its optimum, O(n) and a few
// nanoseconds, so the time is the method's: sampling, updates, bookkeeping.
// When a run stops it is restarted outside the timed region.
#include "safeprio/optimize/optimizer.hpp"

#include <benchmark/benchmark.h>

#include <memory>

namespace {

using namespace safeprio::optimize;

/// min Σx² s.t. 1 − mean(x) ≤ 0: the optimum x = 1 lies on the constraint, so
/// a constrained method keeps meeting infeasible samples.
void evaluate(const Eigen::VectorXd& x, Evaluation& e, EvaluationMode mode) {
  e.g.resize(1);
  e.g[0] = 1.0 - x.mean();
  e.objective_evaluated = !(mode == EvaluationMode::kConstraintsFirst && e.g[0] > 0.0);
  e.f = e.objective_evaluated ? x.squaredNorm() : std::numeric_limits<double>::quiet_NaN();
}

OptimizerSettings settings(int n) {
  OptimizerSettings s;
  s.bounds = {Eigen::VectorXd::Constant(n, -14.0), Eigen::VectorXd::Constant(n, 14.0)};
  s.x0 = Eigen::VectorXd::Constant(n, 3.0);
  s.initial_step = Eigen::VectorXd::Constant(n, 2.8);  // exploration 0.1 of the robot box
  s.constraint_count = 1;
  s.max_evaluations = 1L << 40;
  return s;
}

void ask_tell(benchmark::State& state, const char* algo) {
  const int n = static_cast<int>(state.range(0));
  auto optimizer = make_optimizer(algo, settings(n));
  const EvaluationMode mode = optimizer->evaluation_mode();
  std::vector<Evaluation> evaluations;
  long candidates = 0, restarts = 0;
  for (auto _ : state) {
    if (!optimizer->stop().empty()) {
      state.PauseTiming();
      optimizer = make_optimizer(algo, settings(n));
      ++restarts;
      state.ResumeTiming();
    }
    const std::vector<Eigen::VectorXd> xs = optimizer->ask();
    evaluations.resize(xs.size());
    for (std::size_t k = 0; k < xs.size(); ++k) evaluate(xs[k], evaluations[k], mode);
    optimizer->tell(xs, evaluations);
    candidates += static_cast<long>(xs.size());
  }
  state.SetItemsProcessed(candidates);
  state.counters["candidates_per_iteration"] =
      static_cast<double>(candidates) / static_cast<double>(state.iterations());
  state.counters["restarts"] = static_cast<double>(restarts);
}

BENCHMARK_CAPTURE(ask_tell, cmaes11_constrained, "cmaes11-constrained")->Arg(15)->Arg(25)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(ask_tell, cmaes, "cmaes")->Arg(15)->Arg(25)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(ask_tell, cmaes_adaptive, "cmaes-adaptive")->Arg(15)->Arg(25)->Unit(benchmark::kMicrosecond);

}  // namespace
