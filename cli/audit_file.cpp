#include "audit_file.hpp"

#include "params.hpp"
#include "safeprio/engine/rollout/geometry_audit.hpp"

#include <iostream>

namespace safeprio::cli {

nlohmann::json audit_document(const engine::Scenario& scenario,
                              const std::vector<std::pair<std::string, std::vector<double>>>& solutions,
                              const std::string& source) {
  const engine::ScenarioModel model(scenario, /*with_geometry=*/true);
  nlohmann::json out;
  out["format"] = "safeprio-audit";
  out["scenario"] = model.scenario().name;
  nlohmann::json audits = nlohmann::json::array();
  int touching = 0;
  for (const auto& [label, values] : solutions) {
    const Eigen::VectorXd params = checked_params(model.scenario(), values, source + ": " + label + " params");
    const engine::GeometryAudit audit = engine::audit_geometry(model, params);
    nlohmann::json a = audit.json();
    a["solution"] = label;
    audits.push_back(std::move(a));
    touching += audit.touches() ? 1 : 0;
    std::cerr << "audit " << label << ": " << audit.summary() << " (" << audit.violated << " of " << audit.constraints
              << " constraints violated)\n";
  }
  out["touching"] = touching;
  out["audits"] = std::move(audits);
  return out;
}

}  // namespace safeprio::cli
