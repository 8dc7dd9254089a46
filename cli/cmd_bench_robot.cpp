// `safeprio bench robot`: the paper's comparison of the optimizers on robot
// scenarios (Sec. IV, Fig. 7 bottom row), see engine/experiment/robot_bench.hpp.
#include "assets.hpp"
#include "bench_robot.hpp"
#include "options.hpp"

#include "safeprio/engine/batch/mpi_run.hpp"
#include "safeprio/engine/experiment/checkpoint.hpp"
#include "safeprio/engine/experiment/interrupt_scope.hpp"
#include "safeprio/engine/experiment/robot_bench.hpp"
#include "safeprio/reports/report.hpp"
#include "safeprio/version.hpp"

#include <unistd.h>

#include <filesystem>
#include <limits>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>

namespace safeprio::cli {
namespace {

namespace fs = std::filesystem;

struct BenchRobotOptions {
  engine::RobotBenchConfig config;
  int threads = 0;
  bool mpi = false;
  long checkpoint_every = 200;
  bool resume = false;
  bool quiet = false;
  bool no_report = false;
  std::string out;
};

/// A scenario argument: a path (it has a '/' or ends in .yaml/.yml), or the
/// stem of a file in assets/scenarios of the current directory, else of the
/// bundled scenarios (assets.hpp: $SAFEPRIO_DATA_DIR or share/safeprio).
std::string resolve_scenario(const std::string& arg) {
  const fs::path p(arg);
  std::error_code ec;
  if (arg.find('/') != std::string::npos || p.extension() == ".yaml" || p.extension() == ".yml") {
    if (!fs::is_regular_file(p, ec))
      throw std::invalid_argument("bench robot: --scenarios: no scenario file '" + arg + "'");
    return arg;
  }
  std::vector<fs::path> dirs{fs::path("assets/scenarios")};
  if (const fs::path data = data_dir(); !data.empty()) dirs.push_back(data / "scenarios");
  for (const auto& d : dirs)
    if (fs::is_regular_file(d / (arg + ".yaml"), ec)) return (d / (arg + ".yaml")).string();
  std::string known;
  for (const auto& d : dirs) {
    if (!fs::is_directory(d, ec)) continue;
    for (const auto& e : fs::directory_iterator(d, ec))
      if (e.path().extension() == ".yaml") known += (known.empty() ? "" : ", ") + e.path().stem().string();
    break;
  }
  throw std::invalid_argument("bench robot: --scenarios: unknown scenario '" + arg + "' (known: " + known +
                              "; or give a path to a scenario file)");
}

engine::RobotBenchConfig resolved(const BenchRobotOptions& o) {
  engine::RobotBenchConfig c = o.config;
  c.scenario_files.clear();
  for (const auto& s : c.scenario_args) c.scenario_files.push_back(resolve_scenario(s));
  return c;
}

int report_outcome(const BenchRobotOptions& o, const engine::RobotBenchOutcome& outcome) {
  if (!outcome.complete) {
    std::cerr << "interrupted by signal " << outcome.interrupt_signal << "; the finished cells and the running one's "
              << "checkpoint are in " << o.out << "/cells\nresume with the same command and --resume\n";
    return 128 + outcome.interrupt_signal;
  }
  std::cout << outcome.summary_table
            << "feasible: every constraint value of a full rollout of the best <= 0 (tolerance 0)\n"
            << "touching: bests whose geometry touches or penetrates an obstacle (the whole-geometry audit of "
               "every link, cells/*/audit.json), of those audited\n";
  for (const auto& cell : outcome.results["cells"]) {
    const nlohmann::json& t = cell["bests_touching"];
    if (t.is_number_integer() && t.get<int>() > 0)
      std::cerr << "WARNING: " << t.get<int>() << " of " << o.config.reps << " bests of " << cell["algo"].get<std::string>()
                << " on " << cell["problem"].get<std::string>()
                << " touch an obstacle with their geometry, though the scenario's constraints may call them feasible "
                   "(cells/" << cell["problem"].get<std::string>() << "__" << cell["algo"].get<std::string>()
                << "/audit.json)\n";
    else if (t.is_null())
      std::cerr << "note: " << cell["problem"].get<std::string>() << " with " << cell["algo"].get<std::string>() << ": "
                << cell.value("audit_error", std::string("not audited")) << "\n";
  }
  std::cout
            << "wrote " << o.out << "/results.json and summary.csv (" << outcome.results["runs"].size() << " runs)\n";
  if (!o.no_report) {
    const auto files = reports::write_report(o.out);
    std::cout << "report: " << files.size() << " files, " << o.out << "/report.md\n";
  }
  return kSuccess;
}

engine::RobotBenchOptions bench_options(const BenchRobotOptions& o) {
  engine::RobotBenchOptions options;
  options.out_dir = o.out;
  options.threads = o.threads;
  options.checkpoint_every = o.checkpoint_every;
  options.resume = o.resume;
  options.version = kVersion;
  options.progress = o.quiet ? nullptr : &std::cerr;
  return options;
}

int run_bench_robot(const BenchRobotOptions& o) {
  const engine::RobotBenchConfig config = resolved(o);
  engine::RobotBenchOptions options = bench_options(o);
  const engine::InterruptScope scope;
  options.interrupt = &scope.received();
  return report_outcome(o, engine::run_robot_bench(config, options));
}

/// Rank 0's side of the cells: one MpiDispatcher per cell.
class MpiCells final : public engine::RemoteCells {
 public:
  MpiCells(const engine::MpiSession& session, std::vector<int> slots) : session_(session), slots_(std::move(slots)) {}
  const engine::RemoteEvaluator* begin(const engine::ScenarioModel& model) override {
    dispatcher_ = std::make_unique<engine::MpiDispatcher>(session_, slots_, model.scenario().parameter_count());
    return dispatcher_.get();
  }
  void end(int exit_code) override {
    dispatcher_->finish(exit_code);
    dispatcher_.reset();
  }

 private:
  const engine::MpiSession& session_;
  std::vector<int> slots_;
  std::unique_ptr<engine::MpiDispatcher> dispatcher_;
};

// SPMD under mpirun (docs/MPI.md): every rank loads every cell; rank 0 runs
// the benchmark, the workers serve the cells' evaluations in the same order.
int run_bench_robot_mpi(const BenchRobotOptions& o) {
  const engine::MpiSession session;
  std::vector<engine::Scenario> cells;
  std::string error;
  engine::RobotBenchConfig config;
  try {
    config = resolved(o);
    cells = engine::robot_bench_cells(config);
  } catch (const std::exception& e) {
    error = e.what();
  }
  std::string text = kVersion;
  for (const auto& s : cells) text += engine::to_yaml(s);
  const std::uint64_t fingerprint = std::stoull(engine::fnv1a64_hex(text), nullptr, 16);
  const int threads = engine::resolve_thread_count(o.threads);
  const engine::RankAgreement agreement = engine::agree_on_experiment(session, error, fingerprint, threads);
  if (!agreement.agreed()) {
    if (!agreement.error.empty()) std::cerr << "safeprio: error: " << agreement.error << '\n';
    return kBadInput;
  }
  if (session.rank() != 0) {
    for (const auto& s : cells) {
      const engine::ScenarioModel model(s);
      const int code = engine::run_worker_rank(session, model, threads, kBadInput);
      if (code != 0) return code;
    }
    return kSuccess;
  }
  MpiCells remote(session, agreement.slots);
  engine::RobotBenchOptions options = bench_options(o);
  options.remote = &remote;
  const engine::InterruptScope scope;
  options.interrupt = &scope.received();
  return report_outcome(o, engine::run_robot_bench(config, options));
}

}  // namespace

RunFunction setup_bench_robot(CLI::App& bench) {
  auto o = std::make_shared<BenchRobotOptions>();
  o->config.scenario_args = {"rb1", "rb2"};
  CLI::App* robot = bench.add_subcommand(
      "robot", "Compare the optimizers on robot scenarios from their feasible starts (paper Sec. IV, Fig. 7)");
  robot->add_option("--scenarios", o->config.scenario_args,
                    "Scenarios: names in assets/scenarios (rb1, rb2, ...) or paths to scenario files")
      ->delimiter(',')
      ->capture_default_str();
  robot->add_option("--algos", o->config.algos, "Optimizers by registry name")->delimiter(',')->capture_default_str();
  robot->add_option("--reps", o->config.reps, "Repetitions per scenario and optimizer")->capture_default_str();
  robot->add_option("--budget", o->config.budget, "Evaluations (rollouts) per run (the CMA-ES methods need at least one generation, "
                  "lambda; slsqp evaluates at least its start)")->capture_default_str();
  robot->add_option("--exploration", o->config.exploration, "Initial step as a fraction of the box width")
      ->capture_default_str();
  robot->add_option("--threads", o->threads, "Worker threads (0 = all); results do not depend on it")
      ->check(non_negative_integer(std::numeric_limits<int>::max()))
      ->capture_default_str();
  robot->add_flag("--mpi", o->mpi, "Share the rollouts with the other ranks of an mpirun job (docs/MPI.md)");
  robot->add_option("--seed", o->config.seed, "Seed of the whole benchmark")->check(seed_value())->capture_default_str();
  robot->add_option("--checkpoint-every", o->checkpoint_every,
                    "Checkpoint a running repetition every N evaluations (0 = only when interrupted)")
      ->check(non_negative_integer(std::numeric_limits<int>::max()))
      ->capture_default_str();
  robot->add_flag("--resume", o->resume,
                  "Continue the benchmark in --out: keep its finished cells, continue the running one");
  robot->add_flag("--quiet", o->quiet, "No progress lines on stderr");
  robot->add_flag("--no-report", o->no_report, "Do not render the PNG report");
  robot->add_option("--out", o->out, "Output directory (results.json, summary.csv, cells/, report)")->required();
  return [o] { return o->mpi ? run_bench_robot_mpi(*o) : run_bench_robot(*o); };
}

}  // namespace safeprio::cli
