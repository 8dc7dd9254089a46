#include "safeprio/engine/experiment/audit_document.hpp"

#include "safeprio/engine/scenario/params.hpp"
#include "safeprio/optimize/fork_join.hpp"

#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include <ostream>

namespace safeprio::engine {

std::vector<GeometryAudit> audit_solutions(const ScenarioModel& model, const std::vector<LabelledParams>& solutions,
                                           const std::string& source, int threads) {
  std::vector<Eigen::VectorXd> params;
  params.reserve(solutions.size());
  for (const auto& [label, values] : solutions)
    params.push_back(checked_params(model.scenario(), values, source + ": " + label + " params"));
  std::vector<GeometryAudit> audits(solutions.size());
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  optimize::ForkJoin edges;
  arena.execute(edges.task([&] {
    tbb::parallel_for(std::size_t{0}, audits.size(),
                      edges.task([&](std::size_t i) { audits[i] = audit_geometry(model, params[i]); }));
  }));
  edges.join();
  return audits;
}

nlohmann::json audit_document(const std::string& scenario_name, const std::vector<LabelledParams>& solutions,
                              const std::vector<GeometryAudit>& audits, std::ostream* log) {
  nlohmann::json out;
  out["format"] = "safeprio-audit";
  out["scenario"] = scenario_name;
  nlohmann::json list = nlohmann::json::array();
  int touching = 0;
  for (std::size_t i = 0; i < audits.size(); ++i) {
    const GeometryAudit& audit = audits[i];
    nlohmann::json a = audit.json();
    a["solution"] = solutions[i].first;
    list.push_back(std::move(a));
    touching += audit.touches() ? 1 : 0;
    if (log)
      *log << "audit " << solutions[i].first << ": " << audit.summary() << " (" << audit.violated << " of "
           << audit.constraints << " constraints violated)\n";
  }
  out["touching"] = touching;
  out["audits"] = std::move(list);
  return out;
}

nlohmann::json audit_document(const Scenario& scenario, const std::vector<LabelledParams>& solutions,
                              const std::string& source, int threads, std::ostream* log) {
  const ScenarioModel model(scenario, /*with_geometry=*/true);
  return audit_document(model.scenario().name, solutions, audit_solutions(model, solutions, source, threads), log);
}

}  // namespace safeprio::engine
