// log.csv rows (docs/FORMATS.md): one per iteration of a repetition, from the
// optimizer after tell() and its LogTracker. The header is log_header()
// (experiment.hpp).
#pragma once

#include "safeprio/engine/experiment/checkpoint.hpp"
#include "safeprio/optimize/optimizer.hpp"

#include <string>
#include <vector>

namespace safeprio::engine {

/// The optimizer's diagnostic `name` ("sigma", "axis_ratio", ...), NaN when it has none.
double diagnostic(const optimize::Optimizer& optimizer, const std::string& name);

/// Adds an iteration's evaluations to the running totals.
void count_evaluations(LogTracker& tracker, const std::vector<optimize::Evaluation>& evaluations);

/// The iteration's row (with its '\n'), after count_evaluations() has seen it.
std::string log_row(int rep, int dimension, const LogTracker& tracker, const optimize::Optimizer& optimizer,
                    const std::vector<optimize::Evaluation>& evaluations);

}  // namespace safeprio::engine
