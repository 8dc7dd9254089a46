// result.json (docs/FORMATS.md) of a complete run.
#pragma once

#include "safeprio/engine/experiment/experiment.hpp"

#include <nlohmann/json.hpp>

#include <string>

namespace safeprio::engine {

/// Where the run's evaluations ran; the only part of result.json (with
/// wall_s) that may differ between runs of the same experiment.
struct ExecutionFigures {
  int threads = 0;
  int remote_slots = 0;
  int resumes = 0;
};

/// result.json for `result` (complete: its repetitions, best and totals set).
nlohmann::json result_json(const ScenarioModel& model, const ExperimentResult& result, const std::string& version,
                           const ExecutionFigures& execution);

}  // namespace safeprio::engine
