// `safeprio start SCENARIO --out FILE [--from-zero]`: a feasible
// optimizer.start found by a phase-1 search (engine/experiment/start_search.hpp),
// written as a copy of the scenario. Exit 0 with the file written, 1 when no
// feasible point is found within the budget (nothing written), 2 for bad input.
#include "assets.hpp"
#include "command.hpp"
#include "options.hpp"
#include "safeprio/engine/batch/rollout_problem.hpp"
#include "safeprio/engine/experiment/start_search.hpp"
#include "safeprio/optimize/file_output.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <numeric>
#include <optional>
#include <sstream>

namespace safeprio::cli {
namespace {

namespace fs = std::filesystem;

struct StartOptions {
  std::string scenario;
  std::string out;
  bool from_zero = false;
  std::string algorithm = "cmaes";
  long budget = 1000;
  std::optional<std::uint64_t> seed;
  int threads = 0;
  bool force = false;
};

// The violated constraints of `e`, worst first: "NAME = VALUE", at most `most`.
std::string violated_list(const engine::ScenarioModel& model, const optimize::Evaluation& e, std::size_t most) {
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < e.g.size(); ++i)
    if (!(e.g[i] <= 0.0)) order.push_back(i);
  std::stable_sort(order.begin(), order.end(), [&e](std::size_t a, std::size_t b) {
    return std::isnan(e.g[b]) ? false : std::isnan(e.g[a]) || e.g[a] > e.g[b];
  });
  std::ostringstream text;
  text << std::setprecision(4);
  for (std::size_t k = 0; k < std::min(most, order.size()); ++k)
    text << (k ? ", " : "") << model.constraint_names()[order[k]] << " = " << e.g[order[k]];
  if (order.size() > most) text << ", and " << order.size() - most << " more";
  return text.str();
}

// The trace's improvements, at most `most` of them (the first, the last and
// evenly spaced ones between).
std::vector<engine::StartSearchStep> improvements(const std::vector<engine::StartSearchStep>& trace, std::size_t most) {
  std::vector<engine::StartSearchStep> kept;
  for (const auto& s : trace)
    if (kept.empty() || s.violation < kept.back().violation) kept.push_back(s);
  if (kept.size() <= most) return kept;
  std::vector<engine::StartSearchStep> thinned;
  for (std::size_t k = 0; k < most; ++k) thinned.push_back(kept[k * (kept.size() - 1) / (most - 1)]);
  return thinned;
}

int run_start(const StartOptions& o) {
  // Refused before the search spends its budget.
  std::error_code error;
  if (fs::exists(o.out, error) && !o.force)
    throw std::invalid_argument("--out " + o.out + " exists; give --force to replace it");
  if (fs::is_directory(o.out, error)) throw std::invalid_argument("--out " + o.out + " is a directory; give a file name");

  engine::Scenario scenario = engine::load_scenario(o.scenario);
  const engine::ScenarioModel model(scenario);
  engine::StartSearchOptions options;
  options.from_zero = o.from_zero;
  options.algorithm = o.algorithm;
  options.budget = o.budget;
  options.seed = o.seed.value_or(model.scenario().seed);
  options.threads = capped_threads(o.threads);

  const auto& s = model.scenario();
  std::cout << std::setprecision(6) << "start search for " << s.name << " (" << s.parameter_count() << " parameters, "
            << model.constraint_count() << " constraints) from "
            << (o.from_zero ? "all-off priorities (every parameter 0: alpha = 0)" : "the scenario's optimizer.start")
            << ", " << o.algorithm << " on the summed violation, budget " << o.budget << " rollouts\n";
  const engine::StartSearchResult r = engine::search_start(model, options);

  const optimize::Evaluation& given = r.at_given;
  if (given.feasible()) {
    std::cout << "at the start: no constraint violated; it is feasible as it is\n";
  } else {
    std::cout << "at the start: " << given.violated_count() << " of " << given.g.size()
              << " constraints violated, summed violation " << given.violation()
              << (given.status.empty() ? "" : " (" + given.status + ")") << "\n  " << violated_list(model, given, 10)
              << "\nsummed violation by evaluations:\n";
    for (const auto& step : improvements(r.trace, 12))
      std::cout << "  " << std::setw(7) << step.evaluations << "  " << std::setw(12) << step.violation << "  ("
                << step.violated << " violated)\n";
  }
  if (!r.found) {
    std::ostringstream message;
    message << std::setprecision(6) << "no feasible start found within " << r.evaluations << " rollouts ("
            << o.algorithm << ", budget " << o.budget << "); the least summed violation, " << r.at_best.violation()
            << ", leaves " << r.at_best.violated_count() << " constraints violated, the worst: "
            << violated_list(model, r.at_best, 5)
            << (r.at_best.status.empty() ? "" : " (" + r.at_best.status + ")")
            << "; nothing written. Raise --budget, try --from-zero, or relax those constraints";
    std::cerr << "safeprio: " << message.str() << "\n";
    return kCheckFailed;
  }
  if (!given.feasible()) std::cout << "found a feasible start after " << r.evaluations << " rollouts\n";

  // The copy: the scenario as parsed with that start, its files as absolute
  // paths so that it loads from any folder.
  scenario.optimizer.start = r.best;
  scenario.robot.urdf = fs::absolute(scenario.robot.urdf).lexically_normal().string();
  for (auto& [name, dir] : scenario.robot.packages) dir = fs::absolute(dir).lexically_normal().string();
  optimize::write_file_atomic(o.out, "# safeprio start " + fs::path(o.scenario).filename().string() +
                                         (o.from_zero ? " --from-zero" : "") + ": a feasible optimizer.start after " +
                                         std::to_string(r.evaluations) + " rollouts\n" + engine::to_yaml(scenario));
  // What `optimize` will read: the written file, parsed and rolled out again.
  const engine::ScenarioModel written(engine::load_scenario(o.out));
  const engine::RolloutProblem check(written);
  if (!check.evaluate(written.scenario().optimizer.start, optimize::EvaluationMode::kFull).feasible())
    throw std::runtime_error(o.out + ": the written optimizer.start is not feasible when read back");
  std::cout << "wrote " << o.out << " (optimizer.start feasible); run it with: safeprio optimize " << o.out << "\n";
  return kSuccess;
}

RunFunction setup_start(CLI::App& app) {
  auto o = std::make_shared<StartOptions>();
  add_scenario_argument(app, o->scenario, "Scenario file (YAML) or bundled scenario name");
  app.add_option("--out", o->out, "Scenario file to write: a copy with the feasible optimizer.start")->required();
  app.add_flag("--from-zero", o->from_zero,
               "Start from all-off priorities (every parameter 0, alpha = 0) instead of the scenario's optimizer.start");
  app.add_option("--algorithm", o->algorithm,
                 "Phase-1 method (a registered optimizer that accepts an infeasible start)")
      ->capture_default_str();
  app.add_option("--budget", o->budget, "Rollouts at most, the start's included")
      ->check(positive_integer(100000000))
      ->capture_default_str();
  app.add_option("--seed", o->seed, "Seed of the search (default: the scenario's seed)")->check(seed_value());
  app.add_option("--threads", o->threads, "Worker threads (0 = all cores); results do not depend on it")
      ->check(non_negative_integer())
      ->capture_default_str();
  app.add_flag("--force", o->force, "Replace an existing --out file");
  return [o] { return run_start(*o); };
}

const CommandRegistrar registrar{
    {"start", "Find a feasible optimizer.start (phase-1 search on the summed violation) and write a scenario copy",
     setup_start}};

}  // namespace
}  // namespace safeprio::cli
