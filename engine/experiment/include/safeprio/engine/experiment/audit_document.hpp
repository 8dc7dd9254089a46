// The whole-geometry audit of stored solutions as a JSON document
// (docs/GEOMETRY.md, "The audit"): written as audit.json by `safeprio
// optimize` (the best), `safeprio audit` and `safeprio bench robot` (every
// repetition's best of a cell, cells/<cell>/audit.json).
#pragma once

#include "safeprio/engine/rollout/geometry_audit.hpp"
#include "safeprio/engine/scenario/scenario.hpp"

#include <nlohmann/json.hpp>

#include <iosfwd>
#include <string>
#include <utility>
#include <vector>

namespace safeprio::engine {

/// A labelled parameter vector ("best", "repetition 3", "baseline").
using LabelledParams = std::pair<std::string, std::vector<double>>;

/// The audits of `solutions` on `model` (loaded with its geometry:
/// ScenarioModel(scenario, true)), in their order, each re-simulated on its
/// own rollout, `threads` at a time (< 1: all cores; the results do not
/// depend on it). Every vector is checked against the scenario first
/// (checked_params: std::invalid_argument naming `source`, the label and the
/// element).
std::vector<GeometryAudit> audit_solutions(const ScenarioModel& model, const std::vector<LabelledParams>& solutions,
                                           const std::string& source, int threads = 1);

/// The document of those audits: format "safeprio-audit", scenario,
/// audits[] (GeometryAudit::json() plus "solution", the label) and touching
/// (how many touch). One summary line per audit goes to `log` (nullptr: none).
nlohmann::json audit_document(const std::string& scenario_name, const std::vector<LabelledParams>& solutions,
                              const std::vector<GeometryAudit>& audits, std::ostream* log = nullptr);

/// Loads `scenario`'s robot with its collision geometry and audits
/// `solutions` (audit_solutions, then audit_document). A robot whose
/// geometry cannot be loaded throws std::invalid_argument.
nlohmann::json audit_document(const Scenario& scenario, const std::vector<LabelledParams>& solutions,
                              const std::string& source, int threads = 1, std::ostream* log = nullptr);

}  // namespace safeprio::engine
