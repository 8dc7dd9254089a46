// `safeprio optimize SCENARIO`: learn safe task priorities for a scenario
// (engine/experiment.hpp) and write the run directory (docs/FORMATS.md).
#include "command.hpp"
#include "safeprio/engine/experiment.hpp"
#include "safeprio/version.hpp"

#include "safeprio/reports/report.hpp"

#include <unistd.h>

#include <filesystem>
#include <iostream>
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
};

int run_optimize(const OptimizeOptions& o) {
  engine::Scenario scenario = engine::load_scenario(o.scenario);
  if (o.algo) scenario.optimizer.algorithm = *o.algo;
  if (o.budget) scenario.optimizer.budget = *o.budget;
  if (o.reps) scenario.repetitions = *o.reps;
  if (o.seed) scenario.seed = *o.seed;
  const std::string out = o.out.empty() ? "runs/" + scenario.name : o.out;
  const engine::ScenarioModel model(std::move(scenario));

  engine::ExperimentOptions options;
  options.threads = o.threads;
  options.out_dir = out;
  options.version = kVersion;
  options.progress = !o.quiet && isatty(STDERR_FILENO);
  options.progress_stream = &std::cerr;
  const engine::ExperimentResult result = engine::run_experiment(model, options);

  const auto& s = model.scenario();
  std::cout << s.name << " with " << s.optimizer.algorithm << ": start fitness " << result.start.fitness
            << ", best fitness " << result.best.fitness << ", " << result.best.violated_count() << " of "
            << model.constraint_count() << " constraints violated, " << result.evaluations << " evaluations, "
            << result.wall_s << " s\n";
  if (!o.no_report) {
    const auto files = reports::write_report(out);
    std::cout << "report: " << files.size() << " files in " << out << "\n";
  }
  std::cout << "wrote " << out << "/{config.yaml,log.csv,result.json,best_rollout.csv}\n";
  return kSuccess;
}

RunFunction setup_optimize(CLI::App& app) {
  auto o = std::make_shared<OptimizeOptions>();
  app.add_option("scenario", o->scenario, "Scenario file (YAML)")->required()->check(CLI::ExistingFile);
  app.add_option("--algo", o->algo, "Optimizer by registry name (default: the scenario's)");
  app.add_option("--budget", o->budget, "Evaluations per repetition (default: the scenario's)")
      ->check(CLI::PositiveNumber);
  app.add_option("--reps", o->reps, "Independent repetitions (default: the scenario's)")->check(CLI::PositiveNumber);
  app.add_option("--threads", o->threads, "Worker threads (0 = all cores); results do not depend on it")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--seed", o->seed, "Run seed (default: the scenario's)");
  app.add_option("--out", o->out, "Output directory (default: runs/<scenario name>)");
  app.add_flag("--quiet", o->quiet, "No progress line on stderr");
  app.add_flag("--no-report", o->no_report, "Do not render the PNG report");
  return [o] { return run_optimize(*o); };
}

const CommandRegistrar registrar{{"optimize", "Learn safe soft task priorities for a scenario", setup_optimize}};

}  // namespace
}  // namespace safeprio::cli
