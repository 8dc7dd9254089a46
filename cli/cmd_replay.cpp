// `safeprio replay SCENARIO --result DIR/result.json [--audit]`: re-simulates
// the stored best solution and checks that fitness and constraint values are
// bitwise equal to the stored ones (exit 1 if not); --audit adds the
// whole-geometry audit (docs/GEOMETRY.md; exit 1 when a link touches).
#include "assets.hpp"
#include "safeprio/engine/experiment/audit_document.hpp"
#include "command.hpp"
#include "params.hpp"
#include "safeprio/engine/batch/rollout_problem.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>

namespace safeprio::cli {
namespace {

struct ReplayOptions {
  std::string scenario;
  std::string result;
  bool audit = false;
};

// JSON null stands for a non-finite value (see result.json).
bool same(const nlohmann::json& stored, double value) {
  if (stored.is_null()) return !std::isfinite(value);
  return stored.is_number() && stored.get<double>() == value;
}

int run_replay(const ReplayOptions& o) {
  const nlohmann::json stored = read_json_file(o.result);
  const engine::ScenarioModel model(engine::load_scenario(o.scenario));
  // Parameters a run cannot have produced are bad input (exit 2, as for
  // `simulate`), not a replay that differs.
  const Eigen::VectorXd params =
      checked_params(model.scenario(), best_params_of(stored, o.result), o.result + ": best_params");
  for (const char* key : {"best_fitness", "constraints"})
    if (!stored.contains(key)) throw std::invalid_argument(o.result + ": " + key + ": missing key");
  if (!stored["constraints"].is_array())
    throw std::invalid_argument(o.result + ": constraints: expected a list of numbers, got " + stored["constraints"].dump());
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
  bool clear = true;
  if (o.audit) {
    const std::vector<double> values(params.data(), params.data() + params.size());
    const nlohmann::json audit = engine::audit_document(model.scenario(), {{"best", values}}, o.result, 1, &std::cerr);
    clear = audit["touching"].get<int>() == 0;
    std::cout << "audit: " << audit["audits"][0]["summary"].get<std::string>() << "\n";
  }
  return equal && clear ? kSuccess : kCheckFailed;
}

RunFunction setup_replay(CLI::App& app) {
  auto o = std::make_shared<ReplayOptions>();
  add_scenario_argument(app, o->scenario, "Scenario file (YAML) or bundled scenario name");
  app.add_option("--result", o->result, "result.json of a run")->required()->check(CLI::ExistingFile);
  app.add_flag("--audit", o->audit, "Also audit the whole geometry (exit 1 when a link touches an obstacle)");
  return [o] { return run_replay(*o); };
}

const CommandRegistrar registrar{{"replay", "Re-simulate a run's best solution and check it bitwise", setup_replay}};

}  // namespace
}  // namespace safeprio::cli
