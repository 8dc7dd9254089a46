// `safeprio simulate SCENARIO --params v1,... | --result FILE [--out CSV]`:
// one recorded rollout of given priority parameters.
#include "command.hpp"
#include "safeprio/engine/batch/rollout_problem.hpp"

#include <nlohmann/json.hpp>

#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>

namespace safeprio::cli {
namespace {

struct SimulateOptions {
  std::string scenario;
  std::vector<double> params;
  std::string result;
  std::string out;
  int record_stride = 10;
};

std::vector<double> params_from_result(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path + ": cannot open");
  try {
    return nlohmann::json::parse(in).at("best_params").get<std::vector<double>>();
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(path + ": best_params: " + e.what());
  }
}

int run_simulate(const SimulateOptions& o) {
  const engine::ScenarioModel model(engine::load_scenario(o.scenario));
  const auto& s = model.scenario();
  const std::vector<double> values = o.result.empty() ? o.params : params_from_result(o.result);
  const Eigen::VectorXd params = Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
  const std::string source = o.result.empty() ? "--params" : o.result;
  if (params.size() != s.parameter_count())
    throw std::invalid_argument(source + ": expected " + std::to_string(s.parameter_count()) + " parameters (" +
                                std::to_string(s.tasks.size()) + " tasks x " + std::to_string(s.priorities.rbf_per_task) +
                                " RBFs), got " + std::to_string(params.size()));
  if (!s.bounds().contains(params))
    throw std::invalid_argument(source + ": parameters outside the box [" + std::to_string(s.priorities.lower) + ", " +
                                std::to_string(s.priorities.upper) + "]");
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
  app.add_option("scenario", o->scenario, "Scenario file (YAML)")->required()->check(CLI::ExistingFile);
  auto* params = app.add_option("--params", o->params, "Priority parameters v1,v2,... (task-major)")->delimiter(',');
  auto* result = app.add_option("--result", o->result, "Take best_params from a result.json")->check(CLI::ExistingFile);
  params->excludes(result);
  app.add_option("--out", o->out, "Time-series CSV to write");
  app.add_option("--record-stride", o->record_stride, "Record every n-th control step")
      ->check(CLI::PositiveNumber)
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
