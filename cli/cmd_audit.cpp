// `safeprio audit RUN_DIR | RESULT.json | BASELINE.json [--scenario S]
// [--all-repetitions] [--out FILE]`: the whole-geometry audit of a stored
// solution (engine/rollout/geometry_audit.hpp, docs/GEOMETRY.md): every
// link's closest approach to every obstacle over the re-simulated rollout,
// and when. Prints the JSON (or writes it to --out and prints a summary);
// exit 1 when any link touches or penetrates an obstacle, so CI can gate on
// it; 2 on bad input.
#include "safeprio/engine/experiment/audit_document.hpp"
#include "command.hpp"
#include "params.hpp"
#include "safeprio/engine/experiment/regression.hpp"
#include "safeprio/optimize/file_output.hpp"

#include <filesystem>
#include <iostream>
#include <memory>

namespace safeprio::cli {
namespace {

namespace fs = std::filesystem;

struct AuditOptions {
  std::string input;
  std::string scenario;
  bool all_repetitions = false;
  std::string out;
};

// What to audit: the scenario file and one or more labelled parameter vectors.
struct Target {
  std::string scenario;
  std::vector<std::pair<std::string, std::vector<double>>> solutions;
};

Target target_of(const AuditOptions& o) {
  Target t;
  fs::path file(o.input);
  if (fs::is_directory(file)) file /= "result.json";
  const nlohmann::json j = read_json_file(file.string());
  if (j.is_object() && j.value("format", "") == engine::kBaselineFormat) {
    const engine::Baseline b = engine::read_baseline(file.string());
    t.scenario = b.scenario_path();
    t.solutions.emplace_back("baseline", b.params);
  } else {
    t.scenario = (file.parent_path() / "config.yaml").string();
    t.solutions.emplace_back("best", best_params_of(j, file.string()));
    if (o.all_repetitions) {
      if (!j.contains("repetitions") || !j["repetitions"].is_array())
        throw std::invalid_argument(file.string() + ": repetitions: expected a list (a result.json)");
      for (std::size_t i = 0; i < j["repetitions"].size(); ++i)
        t.solutions.emplace_back("repetition " + std::to_string(i),
                                 best_params_of(j["repetitions"][i], file.string() + ": repetitions[" + std::to_string(i) + "]"));
    }
  }
  if (!o.scenario.empty()) t.scenario = o.scenario;
  if (!fs::exists(t.scenario))
    throw std::invalid_argument(o.input + ": its scenario " + t.scenario + " does not exist (give --scenario)");
  return t;
}

int run_audit(const AuditOptions& o) {
  const Target t = target_of(o);
  nlohmann::json out = engine::audit_document(engine::load_scenario(t.scenario), t.solutions, o.input, /*threads=*/0, &std::cerr);
  out["scenario_file"] = t.scenario;
  out["input"] = o.input;
  const int touching = out["touching"].get<int>();
  if (o.out.empty()) {
    std::cout << out.dump(2) << "\n";
  } else {
    optimize::write_file_atomic(o.out, out.dump(2) + "\n");
    std::cerr << "wrote " << o.out << "\n";
  }
  if (touching > 0) {
    std::cerr << "audit: " << touching << " of " << t.solutions.size()
              << " solutions touch an obstacle with their geometry\n";
    return kCheckFailed;
  }
  return kSuccess;
}

RunFunction setup_audit(CLI::App& app) {
  auto o = std::make_shared<AuditOptions>();
  app.add_option("input", o->input, "A run directory, its result.json, or a baseline file")
      ->required()
      ->check(CLI::ExistingPath);
  app.add_option("--scenario", o->scenario, "Scenario file instead of the run's config.yaml or the baseline's scenario")
      ->check(CLI::ExistingFile);
  app.add_flag("--all-repetitions", o->all_repetitions, "Also audit every repetition's best (a result.json)");
  app.add_option("--out", o->out, "Write the JSON here instead of standard output");
  return [o] { return run_audit(*o); };
}

const CommandRegistrar registrar{
    {"audit", "Whole-geometry audit of a stored solution: every link's closest approach to every obstacle (exit 1 "
              "when one touches)",
     setup_audit}};

}  // namespace
}  // namespace safeprio::cli
