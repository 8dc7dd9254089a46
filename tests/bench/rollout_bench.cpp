// Speed of the rollout: µs per control step (controller + Bullet step +
// distances + bookkeeping, i.e. one full 20 s episode divided by its 20000
// steps), rollouts per second, the RB1 control step against the bare Bullet
// step, the parts of a step, and batch throughput at 1 and 2 threads.
// Run: build/bin/rollout_bench (Release).
#include "safeprio/engine/batch/batch_evaluator.hpp"
#include "safeprio/optimize/random.hpp"

#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>

namespace {

using namespace safeprio;

std::shared_ptr<const engine::ScenarioModel> scenario_model(const std::string& name) {
  static std::map<std::string, std::shared_ptr<const engine::ScenarioModel>> cache;
  auto& model = cache[name];
  if (!model)
    model = std::make_shared<const engine::ScenarioModel>(
        engine::load_scenario(SAFEPRIO_SOURCE_DIR "/assets/scenarios/" + name + ".yaml"));
  return model;
}

// Candidates like a search would ask for: the start plus N(0, step²) noise, clipped to the box.
std::vector<Eigen::VectorXd> candidates(const engine::ScenarioModel& model, int count, double step = 2.8) {
  optimize::Rng rng(7);
  std::vector<Eigen::VectorXd> out;
  const auto& s = model.scenario();
  for (int i = 0; i < count; ++i) {
    Eigen::VectorXd x = s.optimizer.start;
    for (int k = 0; k < x.size(); ++k) x(k) = std::clamp(x(k) + step * rng.normal(), s.priorities.lower, s.priorities.upper);
    out.push_back(x);
  }
  return out;
}

// `alpha` empty: the scenario's start parameters (RB: only the elbow task
// on); otherwise fixed priorities for every task.
void full_rollout(benchmark::State& state, const std::string& name, const Eigen::VectorXd& alpha = {}) {
  const auto model = scenario_model(name);
  engine::Rollout rollout(*model);
  const Eigen::VectorXd start = model->scenario().optimizer.start;
  long steps = 0;
  for (auto _ : state) {
    const engine::RolloutResult r = alpha.size() ? rollout.run_fixed_alpha(alpha) : rollout.run(start);
    benchmark::DoNotOptimize(r.fitness);
    steps += r.steps;
  }
  // Inverted rates print as times with SI prefixes (e.g. "5.4us").
  state.counters["time_per_step"] =
      benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["rollouts_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  // One optimization of 5000 full rollouts on one core (the paper's RB2 figure: ~1.7e4 s in Matlab).
  state.counters["time_per_5000_rollouts"] =
      benchmark::Counter(static_cast<double>(state.iterations()) / 5000.0, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_RolloutStartRb1(benchmark::State& state) { full_rollout(state, "rb1"); }
void BM_RolloutStartRb2(benchmark::State& state) { full_rollout(state, "rb2"); }
BENCHMARK(BM_RolloutStartRb1)->Unit(benchmark::kMillisecond)->UseRealTime();
// Every task on (α = 0.5 each): the per-step cost a search mostly pays.
void BM_RolloutAllTasksRb2(benchmark::State& state) { full_rollout(state, "rb2", Eigen::Vector3d::Constant(0.5)); }
BENCHMARK(BM_RolloutStartRb2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RolloutAllTasksRb2)->Unit(benchmark::kMillisecond)->UseRealTime();

// A function of its own, so that a profiler's inclusive count of it is the
// bare steps' cost (valgrind --tool=callgrind).
[[gnu::noinline]] void bare_bullet_steps(engine::SimWorld& world, const Eigen::VectorXd& hold, int steps) {
  for (int k = 0; k < steps; ++k) world.step(hold);
}

// Per iteration: one full 20 s RB1 rollout at the scenario's start (what
// BM_RolloutStartRb1 times), then as many bare Bullet steps of the same world
// from the same start, holding the start's gravity-compensation torque (the
// arm stays near its start). Target: a control step costs at most 1.25 x the
// bare step.
void BM_Rb1RolloutVsBareBulletStep(benchmark::State& state) {
  using Clock = std::chrono::steady_clock;
  const auto model = scenario_model("rb1");
  engine::Rollout rollout(*model);
  const Eigen::VectorXd start = model->scenario().optimizer.start;
  auto& world = rollout.world();
  auto view = world.make_view();
  world.reset(model->scenario().q0, model->scenario().qd0);
  world.update_view(view);
  const Eigen::VectorXd hold = view.bias;
  double control_s = 0.0, bare_s = 0.0;
  long control_steps = 0, bare_steps = 0;
  for (auto _ : state) {
    auto t0 = Clock::now();
    const engine::RolloutResult r = rollout.run(start);
    benchmark::DoNotOptimize(r.fitness);
    control_s += std::chrono::duration<double>(Clock::now() - t0).count();
    control_steps += r.steps;
    world.reset(model->scenario().q0, model->scenario().qd0);
    t0 = Clock::now();
    bare_bullet_steps(world, hold, r.steps);
    benchmark::ClobberMemory();
    bare_s += std::chrono::duration<double>(Clock::now() - t0).count();
    bare_steps += r.steps;
  }
  const double control_us = 1e6 * control_s / static_cast<double>(control_steps);
  const double bare_us = 1e6 * bare_s / static_cast<double>(bare_steps);
  state.counters["control_step_us"] = control_us;
  state.counters["bare_bullet_step_us"] = bare_us;
  state.counters["ratio"] = control_us / bare_us;
}
BENCHMARK(BM_Rb1RolloutVsBareBulletStep)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(5);

// The parts of one step, at the start state of RB2 with every task on.
void BM_StepParts(benchmark::State& state) {
  const auto model = scenario_model("rb2");
  engine::Rollout rollout(*model);
  auto& world = rollout.world();
  auto view = world.make_view();
  world.reset(model->scenario().q0, model->scenario().qd0);
  Eigen::VectorXd u(model->dof()), alpha = Eigen::Vector3d::Constant(0.5);
  Eigen::MatrixXd d(world.n_check_points(), static_cast<Eigen::Index>(world.obstacles().size()));
  const int part = static_cast<int>(state.range(0));
  const control::ViewRequest lean = rollout.controller().view_request(true);
  world.update_view(view, lean);
  rollout.controller().compute(view, alpha, u);
  for (auto _ : state) {
    switch (part) {
      case 0: world.update_view(view, lean); break;                // frames only (what the rollout asks for)
      case 1: rollout.controller().compute(view, alpha, u); break;  // three tasks + one Newton–Euler pass
      case 2: world.check_point_distances(d); break;               // 4 points x 2 walls
      case 3: world.step(u); world.set_state(model->scenario().q0, model->scenario().qd0); break;  // Bullet
      case 4: world.update_view(view); break;                      // frames, M and f
    }
    benchmark::ClobberMemory();
  }
  static const char* names[] = {"update_view", "controller", "distances", "bullet_step+set_state", "update_view_with_M_f"};
  state.SetLabel(names[part]);
}
BENCHMARK(BM_StepParts)->DenseRange(0, 4)->Unit(benchmark::kMicrosecond);

// Throughput of a batch of 8 RB2 candidates (mixed feasible/infeasible, full
// rollouts) at 1 and 2 threads; compare rollouts_per_s for the speed-up.
void BM_BatchRb2(benchmark::State& state) {
  const auto model = scenario_model("rb2");
  const engine::RolloutProblem problem(*model);
  const engine::BatchEvaluator batch(problem, static_cast<int>(state.range(0)));
  const auto xs = candidates(*model, 8);
  batch.evaluate(xs, optimize::EvaluationMode::kFull);  // create the workers
  for (auto _ : state) benchmark::DoNotOptimize(batch.evaluate(xs, optimize::EvaluationMode::kFull));
  state.counters["rollouts_per_s"] = benchmark::Counter(8.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BatchRb2)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// Thread scaling on equal work: 12 candidates (λ of CMA-ES at n = 15) close to
// the feasible start, so every rollout runs the full 20 s. Mixed batches (above)
// also measure load imbalance from rollouts that diverge early.
void BM_BatchRb2FullLength(benchmark::State& state) {
  const auto model = scenario_model("rb2");
  const engine::RolloutProblem problem(*model);
  const engine::BatchEvaluator batch(problem, static_cast<int>(state.range(0)));
  const auto xs = candidates(*model, 12, 0.05);
  batch.evaluate(xs, optimize::EvaluationMode::kFull);  // create the workers
  for (auto _ : state) benchmark::DoNotOptimize(batch.evaluate(xs, optimize::EvaluationMode::kFull));
  state.counters["rollouts_per_s"] = benchmark::Counter(12.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BatchRb2FullLength)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// What stopping at the first violation saves on the same candidates.
void BM_BatchRb2StopAtFirstViolation(benchmark::State& state) {
  const auto model = scenario_model("rb2");
  const engine::RolloutProblem problem(*model);
  const engine::BatchEvaluator batch(problem, 1);
  const auto xs = candidates(*model, 8);
  for (auto _ : state) benchmark::DoNotOptimize(batch.evaluate(xs, optimize::EvaluationMode::kConstraintsFirst));
  state.counters["rollouts_per_s"] = benchmark::Counter(8.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BatchRb2StopAtFirstViolation)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
