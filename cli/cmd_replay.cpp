// `safeprio replay SCENARIO --result DIR/result.json`: re-simulates the stored
// best solution and checks that fitness and constraint values are bitwise
// equal to the stored ones (exit 1 if not).
#include "command.hpp"
#include "safeprio/engine/batch/rollout_problem.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>

namespace safeprio::cli {
namespace {

struct ReplayOptions {
  std::string scenario;
  std::string result;
};

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path + ": cannot open");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(path + ": not valid JSON: " + e.what());
  }
}

// JSON null stands for a non-finite value (see result.json).
bool same(const nlohmann::json& stored, double value) {
  if (stored.is_null()) return !std::isfinite(value);
  return stored.is_number() && stored.get<double>() == value;
}

int run_replay(const ReplayOptions& o) {
  const nlohmann::json stored = read_json(o.result);
  for (const char* key : {"best_params", "best_fitness", "constraints"})
    if (!stored.contains(key)) throw std::invalid_argument(o.result + ": " + key + ": missing key");
  const engine::ScenarioModel model(engine::load_scenario(o.scenario));
  const auto params_list = stored["best_params"].get<std::vector<double>>();
  const Eigen::VectorXd params = Eigen::Map<const Eigen::VectorXd>(params_list.data(), static_cast<Eigen::Index>(params_list.size()));
  if (params.size() != model.scenario().parameter_count())
    throw std::invalid_argument(o.result + ": best_params: expected " +
                                std::to_string(model.scenario().parameter_count()) + " values for " + o.scenario +
                                ", got " + std::to_string(params.size()));
  const engine::RolloutProblem problem(model);
  const engine::RolloutResult r = problem.rollout(params, {});

  bool equal = same(stored["best_fitness"], r.fitness);
  const auto& g = stored["constraints"];
  equal = equal && g.size() == r.constraints.size();
  for (std::size_t i = 0; equal && i < r.constraints.size(); ++i) equal = same(g[i], r.constraints[i]);
  std::cout << std::setprecision(17) << "fitness " << r.fitness << " (stored " << stored["best_fitness"] << "), "
            << r.violated_count() << " of " << r.constraints.size() << " constraints violated"
            << (r.status.empty() ? "" : ", " + r.status) << "\n";
  std::cout << (equal ? "replay matches the stored result bitwise\n" : "replay DIFFERS from the stored result\n");
  return equal ? kSuccess : kCheckFailed;
}

RunFunction setup_replay(CLI::App& app) {
  auto o = std::make_shared<ReplayOptions>();
  app.add_option("scenario", o->scenario, "Scenario file (YAML)")->required()->check(CLI::ExistingFile);
  app.add_option("--result", o->result, "result.json of a run")->required()->check(CLI::ExistingFile);
  return [o] { return run_replay(*o); };
}

const CommandRegistrar registrar{{"replay", "Re-simulate a run's best solution and check it bitwise", setup_replay}};

}  // namespace
}  // namespace safeprio::cli
