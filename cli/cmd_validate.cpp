// `safeprio validate SCENARIO --result RESULT.json --samples N`: re-evaluates a
// stored solution on N fresh perturbations of the scenario's robustness
// section (engine/experiment/validation.hpp) and writes DIR/validation.json
// and DIR/validation.png (docs/ROBUSTNESS.md), with the whole-geometry audit
// of the nominal rollout (docs/GEOMETRY.md) under "audit". Exit 1 when the
// safe fraction is below --threshold or the nominal geometry touches an
// obstacle, 2 on bad input, 74 when a file cannot be written.
#include "assets.hpp"
#include "safeprio/engine/experiment/audit_document.hpp"
#include "command.hpp"
#include "options.hpp"
#include "safeprio/engine/experiment/validation.hpp"
#include "safeprio/optimize/file_output.hpp"
#include "safeprio/reports/validation_figure.hpp"

#include <filesystem>
#include <iomanip>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <system_error>

namespace safeprio::cli {
namespace {

struct ValidateOptions {
  std::string scenario;
  std::string result;
  int samples = 200;
  std::optional<std::uint64_t> seed;
  double threshold = 0.0;
  int threads = 0;
  std::string out;
};

int run_validate(const ValidateOptions& o) {
  const engine::ScenarioModel model(engine::load_scenario(o.scenario));
  const engine::Scenario& s = model.scenario();
  const Eigen::VectorXd params = engine::read_best_params(o.result, s.parameter_count());
  engine::ValidationOptions options;
  options.samples = o.samples;
  options.seed = o.seed ? *o.seed : s.robustness.seed;
  options.threads = capped_threads(o.threads);
  const engine::ValidationSummary summary = engine::validate_solution(model, params, options);

  nlohmann::json json = summary.json();
  json["scenario"] = s.name;
  json["scenario_file"] = s.source_file;
  json["result"] = o.result;
  json["threshold"] = o.threshold;
  // The whole geometry of the nominal rollout, whatever the scenario
  // constrains: perturbed samples are judged by the scenario's constraints,
  // the nominal motion also by every link's shapes.
  std::optional<nlohmann::json> audit;
  try {
    audit = engine::audit_document(s, {{"best", std::vector<double>(params.data(), params.data() + params.size())}}, o.result, 1, &std::cerr);
    json["audit"] = (*audit)["audits"][0];
  } catch (const std::invalid_argument& e) {
    std::cerr << "audit: not run (the robot's collision geometry did not load): " << e.what() << "\n";
  }
  const bool touches = audit && (*audit)["touching"].get<int>() > 0;
  const std::filesystem::path dir(o.out);
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw optimize::WriteError(dir.string() + ": cannot create the output folder: " + error.message());
  optimize::write_file_atomic(dir / "validation.json", json.dump(2) + "\n");
  reports::ValidationFigureData figure;
  figure.title = s.name + ": " + std::to_string(summary.samples) + " fresh perturbations of " +
                 std::filesystem::path(o.result).parent_path().filename().string();
  figure.fitness = summary.fitness();
  for (const auto& sample : summary.per_sample) figure.safe.push_back(sample.safe);
  figure.nominal_fitness = summary.nominal_fitness;
  figure.constraint_names = summary.constraint_names;
  figure.worst = summary.worst;
  figure.violated_samples = summary.violated_samples;
  const std::vector<std::uint8_t> png = reports::validation_figure_png(figure);
  optimize::write_file_atomic(dir / "validation.png",
                              std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));

  const auto& f = json["fitness"];
  std::cout << std::setprecision(6) << s.name << ": " << summary.safe << " of " << summary.samples
            << " fresh perturbations safe (fraction " << summary.safe_fraction() << ", threshold " << o.threshold
            << ")\n"
            << "fitness: nominal " << summary.nominal_fitness << (summary.nominal_safe ? " (safe)" : " (unsafe)")
            << ", perturbed median " << f["median"] << ", q05 " << f["q05"] << ", min " << f["min"] << "\n"
            << "worst constraint: " << json["worst_constraint"].get<std::string>() << "\n"
            << (!audit     ? std::string("geometry: not audited\n")
                : touches ? "UNSAFE GEOMETRY: the nominal rollout touches an obstacle (" +
                                json["audit"]["summary"].get<std::string>() + ")\n"
                          : "geometry: clear (nominal rollout, every link)\n")
            << "wrote " << (dir / "validation.json").string() << ", " << (dir / "validation.png").string() << "\n";
  if (summary.safe_fraction() < o.threshold) {
    std::cerr << "validate: safe fraction " << summary.safe_fraction() << " is below the threshold " << o.threshold
              << "\n";
    return kCheckFailed;
  }
  if (touches) {
    std::cerr << "validate: the nominal rollout's geometry touches an obstacle (audit in validation.json)\n";
    return kCheckFailed;
  }
  return kSuccess;
}

RunFunction setup_validate(CLI::App& app) {
  auto o = std::make_shared<ValidateOptions>();
  add_scenario_argument(app, o->scenario, "Scenario file (YAML) with a robustness section, or bundled scenario name");
  app.add_option("--result", o->result, "result.json of a run (its best_params are validated)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--samples", o->samples, "Fresh perturbations to roll out")->check(positive_integer(1000000));
  app.add_option("--seed", o->seed, "Validation seed (default: the scenario's robustness.seed; the stream is "
                                    "disjoint from the training rollouts)")
      ->check(seed_value());
  app.add_option("--threshold", o->threshold, "Exit 1 when the safe fraction is below this")->check(finite_number(0.0, 1.0));
  app.add_option("--threads", o->threads, "Worker threads (0 = all cores); results do not depend on it")
      ->check(non_negative_integer(std::numeric_limits<int>::max()));
  app.add_option("--out", o->out, "Output directory for validation.json and validation.png")->required();
  return [o] { return run_validate(*o); };
}

const CommandRegistrar registrar{
    {"validate", "Re-evaluate a stored solution on fresh perturbations (safe fraction, fitness spread)", setup_validate}};

}  // namespace
}  // namespace safeprio::cli
