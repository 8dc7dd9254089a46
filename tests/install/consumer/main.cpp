// One rollout of RB1 through the installed library: the replay baseline
// rb1_start's stored solution, simulated again, must give its stored fitness
// (to its replay tolerance). Prints the fitness; exit 0 on a match.
#include "safeprio/engine/rollout/rollout.hpp"
#include "safeprio/engine/scenario/scenario.hpp"
#include "safeprio/engine/scenario/scenario_model.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

int main() {
  const std::string data = SAFEPRIO_PACKAGE_DATA_DIR;
  std::ifstream in(data + "/baselines/rb1_start.json");
  if (!in) {
    std::fprintf(stderr, "consumer: cannot open %s/baselines/rb1_start.json\n", data.c_str());
    return 2;
  }
  const nlohmann::json baseline = nlohmann::json::parse(in);
  const auto params = baseline["solution"]["params"].get<std::vector<double>>();
  const double stored = baseline["solution"]["fitness"].get<double>();
  const double tol = baseline["tolerances"]["replay_rel_tol"].get<double>();

  const safeprio::engine::ScenarioModel model(safeprio::engine::load_scenario(data + "/scenarios/rb1.yaml"));
  safeprio::engine::Rollout rollout(model);
  const auto result = rollout.run(Eigen::Map<const Eigen::VectorXd>(params.data(), static_cast<Eigen::Index>(params.size())));
  std::printf("consumer: rb1 rollout fitness %.17g (stored %.17g), %d violated constraints\n", result.fitness, stored,
              result.violated_count());
  return std::abs(result.fitness - stored) <= tol * std::abs(stored) ? 0 : 1;
}
