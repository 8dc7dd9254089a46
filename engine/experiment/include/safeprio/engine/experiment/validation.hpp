// `safeprio validate`: a stored solution re-evaluated on fresh perturbations
// (docs/ROBUSTNESS.md). The N samples come from the validation seed stream
// (PerturbationDomain::kValidation), which never shares a perturbation with
// the ones an optimization trained on, with the distributions of the
// scenario's robustness section. Sample i depends on (seed, i) only, so the
// summary is bitwise the same for any thread count.
#pragma once

#include "safeprio/engine/scenario/scenario_model.hpp"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace safeprio::engine {

struct ValidationOptions {
  int samples = 200;
  std::uint64_t seed = 1;  ///< validation stream seed (the CLI defaults it to robustness.seed)
  int threads = 1;         ///< < 1: all cores
};

struct ValidationSample {
  double fitness = 0.0;
  bool safe = false;  ///< every constraint held (g ≤ 0) and the rollout did not diverge
  int violations = 0;
  std::string status;
};

struct ValidationSummary {
  int samples = 0;
  std::uint64_t seed = 0;
  int safe = 0;
  double safe_fraction() const { return samples > 0 ? static_cast<double>(safe) / samples : 0.0; }
  std::vector<ValidationSample> per_sample;
  std::vector<std::string> constraint_names;
  std::vector<double> worst;           ///< per constraint: max over the samples of g (≤ 0 held everywhere)
  std::vector<int> violated_samples;   ///< per constraint: samples that violated it
  double nominal_fitness = 0.0;
  bool nominal_safe = false;

  std::vector<double> fitness() const;
  /// validation.json (docs/FORMATS.md).
  nlohmann::json json() const;
};

/// Rolls `params` out on options.samples fresh perturbations of `model`.
/// Throws ScenarioError when the scenario has no robustness section,
/// std::invalid_argument for parameters of the wrong size.
ValidationSummary validate_solution(const ScenarioModel& model, const Eigen::VectorXd& params,
                                    const ValidationOptions& options);

/// best_params of a result.json (docs/FORMATS.md), checked against `dimension`;
/// throws std::invalid_argument naming the file and the key.
Eigen::VectorXd read_best_params(const std::string& result_json, int dimension);

/// Quantile p ∈ [0, 1] of `values` by linear interpolation between order
/// statistics (Hyndman & Fan type 7); NaN when empty.
double sample_quantile(std::vector<double> values, double p);

}  // namespace safeprio::engine
