// The robot benchmark (`safeprio bench robot`): the paper's comparison of the
// optimizers on robot scenarios (Sec. IV, Fig. 7 bottom row) — scenarios ×
// methods × repetitions, every method from the scenario's feasible start,
// judged by m2, m3, m4 — written in the `bench analytic` schema
// (optimize/benchmark_suite.hpp, docs/BENCHMARKS.md "Robot benchmarks").
//
// Each (scenario, method) cell is one experiment (experiment.hpp) with the
// benchmark's repetitions, budget, exploration and a cell seed mixed from
// (seed, scenario, method); its run directory DIR/cells/<scenario>__<method>/
// holds its checkpoint while it runs and its result when done. Together the
// cell directories are the benchmark's checkpoint: a resume keeps the
// finished cells, continues the running one from its checkpoint.json and
// starts the rest, and ends with the same results.json and summary.csv as an
// uninterrupted run (up to the execution fields, see below).
//
// Cells run one after another; the repetitions of a cell run concurrently on
// the threads (and the candidates of a batch on the free ones), and with a
// remote evaluator (MPI) on the other ranks too. Every number depends only on
// the configuration, never on the thread or rank count or the schedule.
//
// Judging: feasibility tolerance 0 — a run's best is feasible when no
// constraint value of a full rollout of it is > 0 (the controller's own
// definition of a violation); m2 is Σ_j max(0, g_j) of that full rollout, m4
// = f(x_best) = −φ (minimized, as in the analytic schema), m3 the settling
// step of the trace of the best feasible f, m1 absent (no known optimum).
// The execution fields — wall_s everywhere and the cells' simulated_steps
// (a resume after a crash simulates again what was lost) — are the only ones
// that differ between two executions.
#pragma once

#include "safeprio/engine/batch/remote_evaluator.hpp"
#include "safeprio/engine/scenario/scenario_model.hpp"

#include <nlohmann/json.hpp>

#include <atomic>
#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

namespace safeprio::engine {

struct RobotBenchConfig {
  /// Scenario files, and the names the command line gave them (the
  /// reproducing command uses the names).
  std::vector<std::string> scenario_files, scenario_args;
  std::vector<std::string> algos{"cmaes-vanilla", "cmaes-adaptive", "cmaes11-constrained", "slsqp"};
  int reps = 40;
  long budget = 5000;
  double exploration = 0.1;
  std::uint64_t seed = 1;
};

/// Evaluation capacity in other processes, cell by cell: begin() before a
/// cell runs (the scenario it evaluates), end() after it, with the cell's
/// exit status (0 when the benchmark goes on). Called for every cell in
/// order, finished ones included, so the other side can follow along.
class RemoteCells {
 public:
  virtual ~RemoteCells() = default;
  virtual const RemoteEvaluator* begin(const ScenarioModel& model) = 0;
  virtual void end(int exit_code) = 0;
};

struct RobotBenchOptions {
  std::string out_dir;  ///< required
  int threads = 0;      ///< < 1: all cores
  long checkpoint_every = 200;
  bool resume = false;
  std::string version = "unknown";
  std::ostream* progress = nullptr;  ///< progress lines (nullptr: none)
  const std::atomic<int>* interrupt = nullptr;
  RemoteCells* remote = nullptr;
};

/// One (scenario, method) cell's effective scenario: the file's scenario with
/// the benchmark's algorithm, budget, repetitions, exploration and cell seed
/// (optimizer options kept only when the method is the scenario's own).
Scenario cell_scenario(const Scenario& base, const std::string& algo, const RobotBenchConfig& config);

/// The effective scenarios of every cell, scenario-major. Throws
/// std::invalid_argument naming the problem: no scenario or method,
/// reps < 1, budget < 1, exploration not in (0, 1], an unknown method, a
/// name listed twice, a start that a method needing a feasible one cannot
/// use (one rollout of each start), and ScenarioError for a bad file.
std::vector<Scenario> robot_bench_cells(const RobotBenchConfig& config);

struct RobotBenchOutcome {
  bool complete = false;
  int interrupt_signal = 0;
  nlohmann::json results;  ///< results.json (complete only)
  std::string summary_csv;
  std::string summary_table;
};

/// Runs (or, with options.resume, continues) the benchmark and, when
/// complete, writes DIR/results.json and DIR/summary.csv.
RobotBenchOutcome run_robot_bench(const RobotBenchConfig& config, const RobotBenchOptions& options);

/// The command line that reproduces the benchmark (threads, MPI, output left out).
std::string robot_bench_command(const RobotBenchConfig& config);

}  // namespace safeprio::engine
