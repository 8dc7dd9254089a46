// `safeprio regress BASELINE.json...`: regression tests of controller changes
// against stored best fitnesses (engine/experiment/regression.hpp, docs/REGRESSION.md).
// Exit 0 when every check passes, 1 when one fails, 2 for bad input.
#include "assets.hpp"
#include "command.hpp"
#include "options.hpp"
#include "safeprio/engine/experiment/regression.hpp"
#include "safeprio/optimize/text.hpp"
#include "safeprio/reports/junit.hpp"
#include "safeprio/reports/report.hpp"
#include "safeprio/version.hpp"

#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>

namespace safeprio::cli {
namespace {

namespace fs = std::filesystem;

struct RegressOptions {
  std::vector<std::string> baselines;
  bool replay_only = false;
  int threads = 0;
  std::string out;
  std::string junit;  ///< JUnit XML: one test case per check
  bool update = false;
  bool report = false;
  std::string create;  ///< a run directory or a scenario file
  bool force = false;  ///< --create may replace an existing BASELINE
  engine::BaselineTolerances tolerances;
};

engine::Provenance provenance_now() { return {kVersion, kCommit, engine::utc_now_iso8601()}; }

// One test case per check: classname the baseline's name, name the check,
// failure message the FAIL line that the console shows.
reports::JunitSuite junit_suite(const std::vector<engine::BaselineOutcome>& outcomes, const engine::Provenance& p) {
  reports::JunitSuite suite{"safeprio regress", p.date, {}};
  for (const auto& outcome : outcomes) {
    for (const auto& c : outcome.checks) {
      const std::string line = engine::describe(outcome, c);
      suite.cases.push_back({fs::path(outcome.file).stem().string(), engine::check_name(c.kind), c.wall_s, !c.passed,
                             c.passed ? std::string() : line, line});
    }
  }
  return suite;
}

nlohmann::json read_result(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw std::invalid_argument(file.string() + ": cannot open");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(file.string() + ": not valid JSON: " + e.what());
  }
}

// --create: a baseline from a run directory (its best) or a scenario (its start).
int create_baseline(const RegressOptions& o) {
  if (o.baselines.size() != 1) throw std::invalid_argument("--create writes exactly one BASELINE file");
  const std::string& file = o.baselines.front();
  std::error_code error;  // the non-throwing overloads: a bad path gets the writer's clear error
  if (!o.force && fs::exists(file, error))
    throw std::invalid_argument(file + ": exists already; --create does not replace a baseline without --force "
                                "(--update rewrites baselines from new results)");
  engine::Baseline b;
  if (fs::is_directory(o.create, error)) {
    const fs::path result_file = fs::path(o.create) / "result.json";
    const nlohmann::json result = read_result(result_file);
    const auto scenario = result.value("scenario_file", std::string());
    if (scenario.empty() || !fs::is_regular_file(scenario, error))
      throw std::invalid_argument(result_file.string() + ": scenario_file: no such scenario file '" + scenario + "'");
    b = engine::baseline_from_result(result, result_file.string(), scenario, file, provenance_now(), o.tolerances);
  } else {
    b = engine::baseline_from_start(o.create, file, provenance_now(), o.tolerances);
  }
  engine::load_baseline_scenario(b);  // the new file must pass its own validation
  engine::write_baseline(b);
  std::cout << "wrote " << file << " (" << (b.kind == engine::BaselineKind::kReplay ? "replay" : "optimization")
            << " baseline of " << b.scenario_path() << ", fitness " << b.fitness << ", " << b.violations
            << " violations)\n";
  return kSuccess;
}

int run_regress(RegressOptions o) {
  if (!o.create.empty()) return create_baseline(o);
  for (auto& file : o.baselines) file = resolve_file_or_bundled(file, "baselines", ".json");
  if (o.report && o.out.empty()) throw std::invalid_argument("--report needs --out DIR");

  // Every baseline and scenario is validated before anything runs, so that
  // bad input fails at once instead of after hours of checks.
  std::vector<engine::Baseline> baselines;
  std::map<std::string, std::string> run_dirs;  // run directory name → baseline
  for (const auto& file : o.baselines) {
    baselines.push_back(engine::read_baseline(file));
    engine::load_baseline_scenario(baselines.back());
    const std::string name = fs::path(file).stem().string();
    if (!o.out.empty() && !run_dirs.emplace(name, file).second)
      throw std::invalid_argument(file + ": same run directory name '" + name + "' as " + run_dirs[name] +
                                  " (--out DIR/<baseline name>)");
  }

  std::vector<engine::BaselineOutcome> outcomes;
  for (const auto& b : baselines) {
    engine::RegressionOptions ro;
    ro.replay_only = o.replay_only;
    ro.threads = capped_threads(o.threads);
    ro.version = kVersion;
    if (!o.out.empty() && b.kind == engine::BaselineKind::kOptimization && !o.replay_only)
      ro.run_dir = (fs::path(o.out) / fs::path(b.file).stem()).string();
    outcomes.push_back(engine::check_baseline(b, ro));
    for (const auto& c : outcomes.back().checks) std::cout << engine::describe(outcomes.back(), c) << std::endl;
    if (o.report && !outcomes.back().run_dir.empty()) reports::write_report(outcomes.back().run_dir);
  }

  const engine::Provenance provenance = provenance_now();
  const nlohmann::json summary = engine::regression_json(outcomes, provenance);
  const int failed = summary["summary"]["failed"];
  std::cout << "regress: " << outcomes.size() << " baselines, " << summary["summary"]["checks"] << " checks: "
            << summary["summary"]["passed"] << " passed, " << failed << " failed\n";
  if (!o.out.empty()) {
    fs::create_directories(o.out);
    const fs::path file = fs::path(o.out) / "regression.json";
    optimize::write_text(file, summary.dump(2) + "\n");
    std::cout << "wrote " << file.string() << "\n";
  }
  if (!o.junit.empty()) {
    reports::write_junit(o.junit, {junit_suite(outcomes, provenance)});
    std::cout << "wrote " << o.junit << "\n";
  }

  if (!o.update) return failed == 0 ? kSuccess : kCheckFailed;
  // An intentional change: store the new results, whatever the checks said,
  // unless a new solution is unsafe.
  int refused = 0;
  for (std::size_t i = 0; i < baselines.size(); ++i) {
    try {
      const engine::Baseline updated = engine::updated_baseline(baselines[i], outcomes[i], provenance);
      engine::write_baseline(updated);
      std::cout << "updated " << updated.file << ": fitness " << updated.fitness << " (was " << baselines[i].fitness
                << "), commit " << updated.provenance.commit << "\n";
    } catch (const engine::BaselineError& e) {
      std::cout << "NOT UPDATED " << e.what() << "\n";
      ++refused;
    }
  }
  return refused == 0 ? kSuccess : kCheckFailed;
}

RunFunction setup_regress(CLI::App& app) {
  auto o = std::make_shared<RegressOptions>();
  app.add_option("baselines", o->baselines, "Baseline files (assets/baselines/*.json) or bundled baseline names (rb1, rb1_start, ...)")
      ->required();
  auto* replay_only = app.add_flag("--replay-only", o->replay_only, "Only re-simulate the stored solutions");
  app.add_option("--threads", o->threads, "Worker threads for the optimizations (0 = all cores); results do not depend on it")
      ->check(non_negative_integer(std::numeric_limits<int>::max()))
      ->capture_default_str();
  auto* out = app.add_option("--out", o->out, "Write DIR/regression.json and each optimization's run directory DIR/<baseline name>");
  auto* junit = app.add_option("--junit", o->junit, "Write a JUnit XML file: one test case per check, the FAIL line as failure message");
  auto* report = app.add_flag("--report", o->report, "Render the report of each optimization's run directory (needs --out)");
  auto* update = app.add_flag("--update", o->update,
                              "Rewrite the baselines from the new results (an intentional change); tolerances are kept");
  auto* create = app.add_option("--create", o->create,
                                "Write the one BASELINE from a run directory (its best: an optimization baseline) or from a "
                                "scenario file (its start: a replay baseline), then exit")
                     ->check(CLI::ExistingPath);
  app.add_option("--replay-rel-tol", o->tolerances.replay_rel_tol, "With --create: allowed relative change of the replayed fitness")
      ->check(finite_number(0.0))
      ->capture_default_str()
      ->needs(create);
  app.add_option("--fitness-drop-tol", o->tolerances.fitness_drop_tol,
                 "With --create: allowed drop of the re-optimized best fitness")
      ->check(finite_number(0.0))
      ->capture_default_str()
      ->needs(create);
  app.add_flag("--clear-geometry", o->tolerances.clear_geometry,
               "With --create: every check also fails when a link of its solution touches an obstacle (the "
               "whole-geometry audit, docs/GEOMETRY.md)")
      ->needs(create);
  app.add_flag("--force", o->force, "With --create: replace an existing BASELINE file")->needs(create);
  create->excludes(replay_only)->excludes(out)->excludes(update)->excludes(report)->excludes(junit);
  return [o] { return run_regress(*o); };
}

const CommandRegistrar registrar{
    {"regress", "Check baselines (stored best fitnesses) against the current controller and optimizer", setup_regress}};

}  // namespace
}  // namespace safeprio::cli
