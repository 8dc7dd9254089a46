// The experiment driver: optimizer × batch evaluator × repetitions, and the
// run directory (docs/FORMATS.md: config.yaml, log.csv, result.json,
// best_rollout.csv).
#pragma once

#include "safeprio/engine/batch_evaluator.hpp"
#include "safeprio/engine/scenario_model.hpp"
#include "safeprio/optimize/optimizer.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

namespace safeprio::engine {

struct ExperimentOptions {
  int threads = 1;
  std::string out_dir;        ///< empty: write nothing
  bool progress = false;      ///< progress line on `progress_stream`
  std::ostream* progress_stream = nullptr;
  std::string version = "unknown";  ///< program version for result.json
  int record_stride = 10;     ///< best_rollout.csv: every n-th control step
};

struct RepetitionResult {
  int rep = 0;
  std::uint64_t seed = 0;
  optimize::OptimizerResult optimizer;
  double best_fitness = std::numeric_limits<double>::quiet_NaN();  ///< φ at optimizer.x_best
  int violations = 0;
  double wall_s = 0.0;
};

struct ExperimentResult {
  Eigen::VectorXd start_params;
  RolloutResult start;            ///< full rollout of the start
  std::vector<RepetitionResult> repetitions;
  int best_rep = -1;              ///< the repetition whose best is reported
  Eigen::VectorXd best_params;
  RolloutResult best;             ///< full, recorded rollout of best_params
  long evaluations = 0;
  long objective_evaluations = 0;
  long simulated_steps = 0;
  double wall_s = 0.0;
  nlohmann::json json;            ///< result.json
};

/// Runs scenario.repetitions independent optimizations (seeds from
/// optimize::repetition_seed(scenario.seed, rep)) and, when out_dir is set,
/// writes the run directory. Throws ScenarioError when the algorithm is
/// unknown or needs a feasible start and the start is infeasible.
ExperimentResult run_experiment(const ScenarioModel& model, const ExperimentOptions& options);

/// The log.csv header for a problem of `dimension` parameters.
std::string log_header(int dimension);

}  // namespace safeprio::engine
