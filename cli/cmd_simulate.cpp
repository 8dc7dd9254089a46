// `safeprio simulate SCENARIO --params v1,... | --result FILE [--repetition K]
// [--out CSV]`: one recorded rollout of given priority parameters (a run's
// best, or the best of its repetition K).
#include "assets.hpp"
#include "command.hpp"
#include "options.hpp"
#include "params.hpp"
#include "safeprio/engine/batch/rollout_problem.hpp"

#include <iomanip>
#include <iostream>
#include <limits>
#include <memory>

namespace safeprio::cli {
namespace {

struct SimulateOptions {
  std::string scenario;
  std::vector<double> params;
  std::string result;
  int repetition = -1;  ///< -1: the run's best_params
  std::string out;
  int record_stride = 10;
};

int run_simulate(const SimulateOptions& o) {
  const engine::ScenarioModel model(engine::load_scenario(o.scenario));
  const auto& s = model.scenario();
  Eigen::VectorXd params;
  if (o.result.empty()) {
    params = checked_params(s, o.params, "--params");
  } else if (o.repetition < 0) {
    params = checked_params(s, best_params_of(read_json_file(o.result), o.result), o.result + ": best_params");
  } else {
    const std::string where = o.result + ": repetitions[" + std::to_string(o.repetition) + "].best_params";
    params = checked_params(s, repetition_best_params_of(read_json_file(o.result), o.repetition, o.result), where);
  }
  const engine::RolloutProblem problem(model);
  const engine::RolloutResult r = problem.rollout(params, {false, o.record_stride});
  std::cout << std::setprecision(10) << "fitness " << r.fitness << ", " << r.violated_count() << " of "
            << r.constraints.size() << " constraints violated" << (r.status.empty() ? "" : ", " + r.status) << "\n";
  for (std::size_t i = 0; i < r.constraints.size(); ++i)
    if (!(r.constraints[i] <= 0.0)) std::cout << "  violated " << model.constraint_names()[i] << " = " << r.constraints[i] << "\n";
  if (!o.out.empty()) {
    r.series.write_csv(o.out);
    std::cout << "wrote " << o.out << " (" << r.series.rows() << " rows)\n";
  }
  return kSuccess;
}

RunFunction setup_simulate(CLI::App& app) {
  auto o = std::make_shared<SimulateOptions>();
  add_scenario_argument(app, o->scenario, "Scenario file (YAML) or bundled scenario name");
  auto* params = app.add_option("--params", o->params, "Priority parameters v1,v2,... (task-major)")->delimiter(',');
  auto* result = app.add_option("--result", o->result, "Take best_params from a result.json")->check(CLI::ExistingFile);
  params->excludes(result);
  app.add_option("--repetition", o->repetition, "With --result: the best of this repetition (0-based) instead of the run's")
      ->check(CLI::Range(0, std::numeric_limits<int>::max()))
      ->needs(result);
  app.add_option("--out", o->out, "Time-series CSV to write");
  app.add_option("--record-stride", o->record_stride, "Record every n-th control step")
      ->check(positive_integer(std::numeric_limits<int>::max()))
      ->capture_default_str();
  return [o, params, result] {
    if (params->count() == 0 && result->count() == 0)
      throw std::invalid_argument("simulate: give --params or --result");
    return run_simulate(*o);
  };
}

const CommandRegistrar registrar{{"simulate", "One recorded rollout of given priorities", setup_simulate}};

}  // namespace
}  // namespace safeprio::cli
