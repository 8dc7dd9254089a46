// Speed of the iCub E2 rollout (17 DOF, four Cartesian tasks + posture, all
// on, nine check points against the wall) against the bare Bullet step of the
// same model, measured in the same run. Target: a control step costs at most
// 1.3 x the bare step (1.5 x with link constraints on all 17 bodies and
// self-collision, BM_IcubE2Geometry*StepVsBareBulletStep); the standing E2
// step (the whole-body iCub on its soles) at most 2 x the bare Bullet step
// of the same floating-base model with contact
// (BM_IcubE2StandingStepVsBareBulletStep). Run: build/bin/icub_bench (Release).
#include "safeprio/engine/rollout/rollout.hpp"

#include <benchmark/benchmark.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

namespace {

using namespace safeprio;
using Clock = std::chrono::steady_clock;

const engine::ScenarioModel& e2() {
  static const engine::ScenarioModel model(engine::load_scenario(SAFEPRIO_SOURCE_DIR "/assets/scenarios/icub_e2.yaml"));
  return model;
}

// E2 with whole-geometry constraints (docs/GEOMETRY.md): the nine check
// points and every link's shapes (17 bodies) against the wall.
const engine::ScenarioModel& e2_geometry() {
  static const engine::ScenarioModel model(
      engine::load_scenario(SAFEPRIO_SOURCE_DIR "/assets/scenarios/icub_e2_geometry.yaml"));
  return model;
}

// A scenario file with no stop at the first violation: every rollout runs
// its whole episode.
engine::Scenario run_to_its_end(const std::string& path) {
  engine::Scenario s = engine::load_scenario(path);
  s.episode.stop_at_first_violation = false;
  return s;
}

// E2 with whole-geometry constraints run to its end (no stop at the first
// violation), for the priorities of the stored E2 best: the hands reach the
// wall, so link × wall pairs are measured by GJK, not culled.
const engine::ScenarioModel& e2_geometry_full() {
  static const engine::ScenarioModel model(run_to_its_end(SAFEPRIO_SOURCE_DIR "/assets/scenarios/icub_e2_geometry.yaml"));
  return model;
}

Eigen::VectorXd stored_e2_best() {
  std::ifstream in(SAFEPRIO_SOURCE_DIR "/assets/baselines/icub_e2.json");
  const std::vector<double> p = nlohmann::json::parse(in).at("solution").at("params").get<std::vector<double>>();
  return Eigen::Map<const Eigen::VectorXd>(p.data(), static_cast<Eigen::Index>(p.size()));
}

// A function of its own, so that a profiler's inclusive count of it is the
// bare steps' cost (valgrind --tool=callgrind, docs/GEOMETRY.md).
[[gnu::noinline]] void bare_bullet_steps(engine::SimWorld& world, const Eigen::VectorXd& hold, int steps) {
  for (int k = 0; k < steps; ++k) world.step(hold);
}

// The side-by-side counters of a benchmark that times whole rollouts
// (control_s seconds over control_steps steps) and then the bare Bullet steps
// of the same world (bare_s over bare_steps): µs per step of each side, their
// ratio and the seconds per rollout.
void side_by_side_counters(benchmark::State& state, double control_s, long control_steps, double bare_s,
                           long bare_steps) {
  const double control_us = 1e6 * control_s / static_cast<double>(control_steps);
  const double bare_us = 1e6 * bare_s / static_cast<double>(bare_steps);
  state.counters["control_step_us"] = control_us;
  state.counters["bare_bullet_step_us"] = bare_us;
  state.counters["ratio"] = control_us / bare_us;
  state.counters["rollout_s"] = control_s / static_cast<double>(state.iterations());
}

// Per iteration: one full 20 s E2 rollout (every task at α = 0.5, or the
// given priority parameters), then 20000 bare Bullet steps of the same world
// from the same start, holding the start's gravity-compensation torque (the
// robot stays near its start).
void step_vs_bare_bullet_step(benchmark::State& state, const engine::ScenarioModel& model,
                              const Eigen::VectorXd* params = nullptr) {
  engine::Rollout rollout(model);
  const Eigen::VectorXd alpha = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(model.scenario().tasks.size()), 0.5);
  auto& world = rollout.world();
  auto view = world.make_view();
  world.reset(model.scenario().q0, model.scenario().qd0);
  world.update_view(view);
  const Eigen::VectorXd hold = view.bias;
  const int steps = model.scenario().episode.steps();
  double control_s = 0.0, bare_s = 0.0;
  long control_steps = 0, bare_steps = 0;
  for (auto _ : state) {
    auto t0 = Clock::now();
    const engine::RolloutResult r = params ? rollout.run(*params) : rollout.run_fixed_alpha(alpha);
    benchmark::DoNotOptimize(r.fitness);
    control_s += std::chrono::duration<double>(Clock::now() - t0).count();
    control_steps += r.steps;
    world.reset(model.scenario().q0, model.scenario().qd0);
    t0 = Clock::now();
    bare_bullet_steps(world, hold, steps);
    benchmark::ClobberMemory();
    bare_s += std::chrono::duration<double>(Clock::now() - t0).count();
    bare_steps += steps;
  }
  side_by_side_counters(state, control_s, control_steps, bare_s, bare_steps);
  state.counters["link_pairs_measured"] =
      static_cast<double>(world.measured_pairs()) / static_cast<double>(state.iterations());
  state.counters["link_pairs_culled"] = static_cast<double>(world.culled_pairs()) / static_cast<double>(state.iterations());
  state.counters["constraints"] = static_cast<double>(model.constraint_count());
}

void BM_IcubE2StepVsBareBulletStep(benchmark::State& state) { step_vs_bare_bullet_step(state, e2()); }
BENCHMARK(BM_IcubE2StepVsBareBulletStep)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

// The same with link constraints on all 17 bodies and self-collision (the
// default for the two-armed iCub), culled as in every run.
void BM_IcubE2GeometryStepVsBareBulletStep(benchmark::State& state) { step_vs_bare_bullet_step(state, e2_geometry()); }
BENCHMARK(BM_IcubE2GeometryStepVsBareBulletStep)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

// The same geometry with the stored E2 best's priorities, the whole 20 s:
// the hands at the wall, the worst case for the link constraints' cost.
void BM_IcubE2GeometryNearWallStepVsBareBulletStep(benchmark::State& state) {
  const Eigen::VectorXd params = stored_e2_best();
  step_vs_bare_bullet_step(state, e2_geometry_full(), &params);
}
BENCHMARK(BM_IcubE2GeometryNearWallStepVsBareBulletStep)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

// --- The standing E2 step (issue 26: at most 2 x the bare Bullet step of the
// same floating-base model with contact).
//
// E2 standing: assets/scenarios/icub_e2_standing.yaml (the whole-body iCub,
// 29 joints, floating base, on both soles; E2's tasks, wall, check points and
// constraints, a CoM task, the legs in the posture task, the balance
// constraints; docs/SCENARIOS.md "Standing"), run to its end: no stop at the
// first violation, so every iteration times the full 20 s.
const engine::ScenarioModel& e2_standing() {
  static const engine::ScenarioModel model(run_to_its_end(SAFEPRIO_SOURCE_DIR "/assets/scenarios/icub_e2_standing.yaml"));
  return model;
}

// Functions of their own, called only in the timed loop, so that a
// profiler's inclusive counts of them are the two sides' costs.
[[gnu::noinline]] engine::RolloutResult standing_rollout(engine::Rollout& rollout, const Eigen::VectorXd& alpha) {
  return rollout.run_fixed_alpha(alpha);
}

[[gnu::noinline]] void bare_floating_steps(engine::SimWorld& world, const std::vector<Eigen::VectorXd>& torques) {
  for (const Eigen::VectorXd& tau : torques) world.step_bare(tau);
}

// Per iteration: one full 20 s standing E2 rollout (E2's tasks at a small
// α = 0.1, the CoM at 1, the posture at 0.5: view, controller, constraints,
// fitness, the Bullet step with contacts, the feet's wrenches, the lost-foot
// check), then its bare Bullet steps (`SimWorld::step_bare`: the torques
// applied, stepSimulation with the same ground and soles, the state read
// back) from the same seated start, replaying the torques the rollout
// applied: the bare robot makes the same motion with the same contacts (a
// constant torque does not balance a standing robot; it falls within 0.5 s
// and a falling robot's step is cheaper). E2's own α = 0.5 lifts a sole on
// the first steps (the paper's stiffness on far targets).
void BM_IcubE2StandingStepVsBareBulletStep(benchmark::State& state) {
  const auto& model = e2_standing();
  engine::Rollout rollout(model);
  const int n_tasks = static_cast<int>(model.scenario().tasks.size());
  Eigen::VectorXd alpha(n_tasks);
  alpha << 0.1, 0.1, 0.1, 0.1, 1.0, 0.5;
  auto& world = rollout.world();
  // The seated start as the rollout resets to it (Rollout's constructor),
  // and the torques it applies.
  const Eigen::VectorXd& q0 = model.scenario().q0;
  const Eigen::VectorXd& qd0 = model.scenario().qd0;
  const engine::BaseState base = world.seat_on_ground(model.robot().base_pose(), q0);
  engine::RolloutOptions options;
  options.record_stride = 1;
  const engine::RolloutResult recorded = rollout.run_fixed_alpha(alpha, options);
  if (recorded.diverged) {
    const std::string message = "the standing rollout fell (" + recorded.status + ")";
    state.SkipWithError(message.c_str());
    return;
  }
  const auto joints = model.robot().joint_names();
  std::vector<Eigen::VectorXd> torques(recorded.series.rows(), Eigen::VectorXd(model.dof()));
  for (std::size_t k = 0; k < torques.size(); ++k)
    for (int i = 0; i < model.dof(); ++i)
      torques[k][i] = recorded.series.at(k, recorded.series.column("u_" + joints[static_cast<std::size_t>(i)]));
  double control_s = 0.0, bare_s = 0.0;
  long control_steps = 0, bare_steps = 0;
  Eigen::Vector3d control_end = Eigen::Vector3d::Zero(), bare_end = Eigen::Vector3d::Zero();
  for (auto _ : state) {
    auto t0 = Clock::now();
    const engine::RolloutResult r = standing_rollout(rollout, alpha);
    benchmark::DoNotOptimize(r.fitness);
    control_s += std::chrono::duration<double>(Clock::now() - t0).count();
    control_steps += r.steps;
    control_end = world.base().pose.translation_m;
    world.reset(base, q0, qd0);
    t0 = Clock::now();
    bare_floating_steps(world, torques);
    benchmark::ClobberMemory();
    bare_s += std::chrono::duration<double>(Clock::now() - t0).count();
    bare_steps += static_cast<long>(torques.size());
    bare_end = world.base().pose.translation_m;
  }
  side_by_side_counters(state, control_s, control_steps, bare_s, bare_steps);
  state.counters["constraints"] = static_cast<double>(model.constraint_count());
  // The replay makes the rollout's motion: the two final base positions (m)
  // apart, and the base's height change over the 20 s (m).
  state.counters["replay_gap_m"] = (bare_end - control_end).norm();
  state.counters["base_dz_m"] = control_end.z() - base.pose.translation_m.z();
}
BENCHMARK(BM_IcubE2StandingStepVsBareBulletStep)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

// The parts of one E2 step at the start state with every task on.
void BM_IcubE2StepParts(benchmark::State& state) {
  const auto& model = e2();
  engine::Rollout rollout(model);
  auto& world = rollout.world();
  auto view = world.make_view();
  world.reset(model.scenario().q0, model.scenario().qd0);
  Eigen::VectorXd u(model.dof());
  const Eigen::VectorXd alpha = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(model.scenario().tasks.size()), 0.5);
  Eigen::MatrixXd d(world.n_check_points(), static_cast<Eigen::Index>(world.obstacles().size()));
  const control::ViewRequest lean = rollout.controller().view_request(true);
  world.update_view(view, lean);
  rollout.controller().compute(view, alpha, u);
  engine::DynamicsWorkspace workspace(model.robot());
  // The controller's last stage alone: Newton–Euler at the q̈ it asked for.
  Eigen::VectorXd qdd = Eigen::VectorXd::Zero(model.dof()), tau(model.dof());
  for (int i = 0; i < rollout.controller().task_count(); ++i) qdd += 0.5 * rollout.controller().task_acceleration(i);
  const int part = static_cast<int>(state.range(0));
  for (auto _ : state) {
    switch (part) {
      case 0: world.update_view(view, lean); break;
      case 1: rollout.controller().compute(view, alpha, u); break;
      case 2: world.check_point_distances(d); break;
      case 3: world.step(u); world.set_state(model.scenario().q0, model.scenario().qd0); break;
      case 4: engine::forward_kinematics(model.robot(), workspace, view.q, view.qd); break;
      case 5: world.inverse_dynamics(qdd, tau); break;
    }
    benchmark::ClobberMemory();
  }
  // update_view reuses the kinematics of the unchanged state: part 4 is the
  // forward-kinematics pass every step adds to it.
  static const char* names[] = {"update_view (kinematics cached)", "controller", "distances", "bullet_step+set_state",
                                "forward_kinematics", "inverse_dynamics (Newton-Euler)"};
  state.SetLabel(names[part]);
}
BENCHMARK(BM_IcubE2StepParts)->DenseRange(0, 5)->Unit(benchmark::kMicrosecond);

}  // namespace
