// The whole-geometry audit as a JSON document (docs/GEOMETRY.md, "The
// audit"): shared by `safeprio audit` and `safeprio optimize`, which writes
// it to the run directory as audit.json for the report.
#pragma once

#include "safeprio/engine/scenario/scenario.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <utility>
#include <vector>

namespace safeprio::cli {

/// Audits every labelled parameter vector on `scenario` (its robot loaded
/// with its collision geometry); `source` names the parameters in messages.
/// The document: scenario, audits[] (engine::GeometryAudit::json() plus
/// "solution"), touching (how many touch). Summaries go to stderr.
nlohmann::json audit_document(const engine::Scenario& scenario,
                              const std::vector<std::pair<std::string, std::vector<double>>>& solutions,
                              const std::string& source);

}  // namespace safeprio::cli
