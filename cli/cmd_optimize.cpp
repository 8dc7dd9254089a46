// `safeprio optimize SCENARIO`: learn safe task priorities for a scenario
// (engine/experiment/experiment.hpp) and write the run directory (docs/FORMATS.md).
#include "assets.hpp"
#include "safeprio/engine/experiment/audit_document.hpp"
#include "command.hpp"
#include "options.hpp"
#include "params.hpp"
#include "safeprio/engine/batch/mpi_run.hpp"
#include "safeprio/engine/experiment/checkpoint.hpp"
#include "safeprio/engine/experiment/experiment.hpp"
#include "safeprio/engine/experiment/interrupt_scope.hpp"
#include "safeprio/optimize/file_output.hpp"
#include "safeprio/engine/experiment/safe_seeds.hpp"
#include "safeprio/version.hpp"

#include "safeprio/reports/report.hpp"

#include <unistd.h>

#include <cctype>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>

namespace safeprio::cli {
namespace {

struct OptimizeOptions {
  std::string scenario;
  std::optional<std::string> algo;
  std::optional<long> budget;
  std::optional<int> reps;
  std::optional<std::uint64_t> seed;
  int threads = 0;
  std::string out;
  bool quiet = false;
  bool no_report = false;
  bool no_audit = false;
  long checkpoint_every = 200;
  long stop_after = 0;
  std::optional<std::string> resume;  ///< set by --resume; empty value: the --out directory
  bool force = false;
  bool mpi = false;
  std::string safe_seeds;  ///< --safe-seeds FILE
};

// A stopped run is not a failure nor bad input: the job is unfinished and
// --resume continues it (sysexits.h EX_TEMPFAIL: "try again later").
constexpr int kStoppedExitCode = 75;

// As the scenario's `repetitions` (engine/scenario/src/scenario.cpp).
constexpr long long kMostRepetitions = 100000;

engine::Scenario load_with_overrides(const OptimizeOptions& o) {
  engine::Scenario scenario = engine::load_scenario(o.scenario);
  if (o.algo) scenario.optimizer.algorithm = *o.algo;
  if (o.budget) scenario.optimizer.budget = *o.budget;
  if (o.reps) scenario.repetitions = *o.reps;
  if (o.seed) scenario.seed = *o.seed;
  // Known-safe points for a safe-exploration method: part of the effective
  // scenario (config.yaml), so that the run reproduces without the file.
  if (!o.safe_seeds.empty())
    scenario.optimizer.options["safe_seeds"] = engine::read_safe_seeds(o.safe_seeds, scenario.parameter_count());
  return scenario;
}

// A scenario name as one file name: no folders, no "..", nothing hidden.
std::string safe_file_name(const std::string& name) {
  std::string safe;
  for (char c : name) safe += std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.' ? c : '_';
  if (safe.empty() || safe.front() == '.') safe.insert(safe.begin(), '_');
  return safe;
}

std::string out_dir(const OptimizeOptions& o, const engine::Scenario& scenario) {
  std::string out = o.out.empty() ? "runs/" + safe_file_name(scenario.name) : o.out;
  if (o.resume && !o.resume->empty()) {
    if (!o.out.empty() && std::filesystem::path(o.out).lexically_normal() !=
                              std::filesystem::path(*o.resume).lexically_normal())
      throw std::invalid_argument("--resume " + *o.resume + " and --out " + o.out + " name different directories");
    out = *o.resume;
  }
  return out;
}

int run_optimize(const OptimizeOptions& o, const engine::ScenarioModel& model, const std::string& out,
                 const engine::RemoteEvaluator* remote) {
  engine::ExperimentOptions options;
  options.threads = capped_threads(o.threads);
  options.out_dir = out;
  options.version = kVersion;
  options.progress = !o.quiet && isatty(STDERR_FILENO);
  options.progress_stream = &std::cerr;
  options.checkpoint_every = o.checkpoint_every;
  options.stop_after = o.stop_after;
  options.resume = o.resume.has_value();
  options.force = o.force;
  options.remote = remote;
  options.stop_file = true;
  const engine::ExperimentResult result = [&] {
    const engine::InterruptScope scope;
    options.interrupt = &scope.received();
    return engine::run_experiment(model, options);
  }();

  const auto& s = model.scenario();
  if (result.status == engine::RunStatus::kAlreadyComplete) {
    std::cout << out << ": the run is already complete (result.json, no checkpoint.json): nothing to resume\n";
  } else if (result.status != engine::RunStatus::kComplete) {
    const bool stopped = result.status == engine::RunStatus::kStopped;
    const bool stop_file = result.status == engine::RunStatus::kStopRequested;
    std::cerr << (stopped     ? "stopped after " + std::to_string(result.session_evaluations) + " evaluations (--stop-after)"
                  : stop_file ? "stopped after " + std::to_string(result.session_evaluations) +
                                    " evaluations by the stop file " +
                                    (std::filesystem::path(out) / engine::kStopFileName).string() + " (removed)"
                              : "interrupted by signal " + std::to_string(result.interrupt_signal))
              << "; checkpoint written to " << result.checkpoint_file
              << "\nresume with the same command and --resume " << out << "\n";
    return stopped || stop_file ? kStoppedExitCode : 128 + result.interrupt_signal;
  } else {
    std::cout << s.name << " with " << s.optimizer.algorithm << ": start fitness " << result.start.fitness
              << ", best fitness " << result.best.fitness << ", " << result.best.violated_count() << " of "
              << model.constraint_count() << " constraints violated, " << result.evaluations << " evaluations, "
              << result.wall_s << " s\n";
  }
  // The whole-geometry audit of the best (docs/GEOMETRY.md), whatever the
  // scenario constrains: the report flags a best that touches. It is written
  // after result.json, so a run killed between the two is completed by its
  // resume: an already complete run without audit.json is audited from the
  // best_params of its result.json.
  const bool complete_unaudited = result.status == engine::RunStatus::kAlreadyComplete &&
                                  !std::filesystem::exists(std::filesystem::path(out) / "audit.json");
  if ((result.status == engine::RunStatus::kComplete || complete_unaudited) && !o.no_audit) {
    // A robot whose collision geometry cannot be loaded (a mesh package
    // the rollouts never needed) leaves the run unaudited, not failed.
    const Eigen::VectorXd params =
        result.status == engine::RunStatus::kComplete
            ? result.best_params
            : checked_params(s, best_params_of(read_json_file(out + "/result.json"), out + "/result.json"),
                             out + "/result.json: best_params");
    const std::vector<double> best(params.data(), params.data() + params.size());
    std::optional<nlohmann::json> audit;
    try {
      audit = engine::audit_document(s, {{"best", best}}, out + "/result.json", 1, &std::cerr);
    } catch (const std::invalid_argument& e) {
      std::cerr << "audit: not run (the robot's collision geometry did not load): " << e.what() << "\n";
    }
    if (audit) optimize::write_file_atomic(out + "/audit.json", audit->dump(2) + "\n");
  }
  if (!o.no_report) {
    const auto files = reports::write_report(out);
    std::cout << "report: " << files.size() << " files in " << out << "\n";
  }
  if (result.status == engine::RunStatus::kComplete)
    std::cout << "wrote " << out << "/{config.yaml,log.csv,result.json,best_rollout.csv}\n";
  return kSuccess;
}

int run_optimize(const OptimizeOptions& o) {
  engine::Scenario scenario = load_with_overrides(o);
  const std::string out = out_dir(o, scenario);
  const engine::ScenarioModel model(std::move(scenario));
  return run_optimize(o, model, out, nullptr);
}

// SPMD under mpirun (docs/MPI.md, engine/batch/mpi_run.hpp): every rank
// loads the scenario; rank 0 runs the experiment, the others evaluate what it
// sends and print nothing.
int run_optimize_mpi(const OptimizeOptions& o) {
  const engine::MpiSession session;
  std::optional<engine::ScenarioModel> model;
  std::string out, error;
  try {
    engine::Scenario scenario = load_with_overrides(o);
    out = out_dir(o, scenario);
    model.emplace(std::move(scenario));
  } catch (const std::exception& e) {
    error = e.what();
  }
  const std::uint64_t fingerprint =
      model ? std::stoull(engine::fnv1a64_hex(engine::to_yaml(model->scenario()) + kVersion), nullptr, 16) : 0;
  const int threads = engine::resolve_thread_count(capped_threads(o.threads));
  const engine::RankAgreement agreement = engine::agree_on_experiment(session, error, fingerprint, threads);
  if (!agreement.agreed()) {
    if (!agreement.error.empty()) std::cerr << "safeprio: error: " << agreement.error << '\n';
    return kBadInput;
  }
  if (session.rank() != 0) return engine::run_worker_rank(session, *model, threads, kBadInput);
  engine::MpiDispatcher dispatcher(session, agreement.slots, model->scenario().parameter_count());
  // The workers leave with rank 0's exit status (2 when this throws: the
  // dispatcher's destructor).
  const int code = run_optimize(o, *model, out, &dispatcher);
  dispatcher.finish(code);
  // What went to the workers: a run's statistics, not part of its result.
  const engine::MpiTraffic traffic = dispatcher.traffic();
  std::cout << "mpi: " << traffic.messages << " messages to " << session.size() - 1 << " worker ranks: "
            << traffic.candidates << " candidates, " << traffic.rollouts << " single rollouts";
  for (std::size_t r = 1; r < traffic.rollouts_by_rank.size(); ++r)
    std::cout << (r == 1 ? " (" : ", ") << "rank " << r << ": " << traffic.rollouts_by_rank[r]
              << (r + 1 == traffic.rollouts_by_rank.size() ? ")" : "");
  std::cout << "\n";
  return code;
}

RunFunction setup_optimize(CLI::App& app) {
  auto o = std::make_shared<OptimizeOptions>();
  add_scenario_argument(app, o->scenario, "Scenario file (YAML) or bundled scenario name (rb1, rb2)");
  app.add_option("--algo", o->algo, "Optimizer by registry name (default: the scenario's)");
  app.add_option("--budget", o->budget, "Evaluations per repetition (default: the scenario's). The CMA-ES methods need at least one "
                 "generation (lambda); slsqp evaluates at least its start, and below 1 + n only its start")
      ->check(positive_integer());
  app.add_option("--reps", o->reps, "Independent repetitions (default: the scenario's)")
      ->check(positive_integer(kMostRepetitions));
  app.add_option("--threads", o->threads, "Worker threads (0 = all cores); results do not depend on it")
      ->check(non_negative_integer(std::numeric_limits<int>::max()))
      ->capture_default_str();
  app.add_option("--seed", o->seed, "Run seed (default: the scenario's)")->check(seed_value());
  app.add_option("--out", o->out, "Output directory (default: runs/<scenario name>)");
  app.add_option("--safe-seeds", o->safe_seeds,
                 "Known-safe parameter vectors for safe-cmaes / safe-trust: a result.json (its violation-free "
                 "bests) or a CSV of vectors");
  app.add_flag("--quiet", o->quiet, "No progress line on stderr");
  app.add_flag("--no-report", o->no_report, "Do not render the PNG report");
  app.add_flag("--no-audit", o->no_audit, "Do not write audit.json (the whole-geometry audit of the best)");
  app.add_option("--checkpoint-every", o->checkpoint_every,
                 "Write DIR/checkpoint.json every N evaluations of a repetition (0 = only when stopped)")
      ->check(non_negative_integer())
      ->capture_default_str();
  app.add_option("--stop-after", o->stop_after,
                 "Stop after N evaluations in this session (summed over repetitions), checkpoint and exit with "
                 "status 75; --resume continues")
      ->check(positive_integer());
  app.add_option("--resume", o->resume,
                 "Continue the run in DIR (default: the --out directory) from its checkpoint.json; the result "
                 "equals an uninterrupted run's")
      ->expected(0, 1);
  app.add_flag("--force", o->force,
               "Replace the run in the --out directory (without it, a directory holding a run is refused)");
  app.add_flag("--mpi", o->mpi,
               "Share the evaluations with the other ranks of an mpirun job (docs/MPI.md); rank 0 writes the run");
  return [o] { return o->mpi ? run_optimize_mpi(*o) : run_optimize(*o); };
}

const CommandRegistrar registrar{{"optimize", "Learn safe soft task priorities for a scenario", setup_optimize}};

}  // namespace
}  // namespace safeprio::cli
