// The constrained (1+1)-CMA-ES with its initial step size calibrated on the
// feasibility rate around the start, registered as "cmaes11-calibrated"
// (optimize/src/cmaes11_calibrated.cpp describes the method,
// docs/FIFTH_METHOD.md its measurements against cmaes11-constrained).
#pragma once

#include "safeprio/optimize/cmaes11_constrained.hpp"

#include <nlohmann/json.hpp>

#include <limits>

namespace safeprio::optimize {

/// Calibration parameters; options keys in brackets. Every other options key
/// is handed to the inner cmaes11-constrained run (which rejects unknown keys).
struct Cmaes11CalibrationParams {
  double sigma0 = 1.0;           ///< first σ tried ["sigma0"]
  long block = 10;               ///< samples per σ tested ["calibration_block"]
  double feasible_target = 0.5;  ///< fraction of feasible samples that accepts a σ ["feasible_target"]
  long max_halvings = 10;        ///< σ is halved at most this often ["max_halvings"]
  double f_target = -std::numeric_limits<double>::infinity();  ///< stop once best feasible f <= this ["f_target"]
  nlohmann::json inner_options = nlohmann::json::object();

  static Cmaes11CalibrationParams from_settings(const OptimizerSettings& settings);
  /// Feasible samples of a block that accept its σ: ⌈feasible_target · block⌉.
  long feasible_needed() const;
  /// Infeasible samples of a block that reject its σ: block − feasible_needed() + 1.
  long infeasible_to_halve() const { return block - feasible_needed() + 1; }
};

/// y with every coordinate outside [lower, upper] mirrored back at the faces
/// it crosses (folded as often as needed): the calibration's box handling.
Eigen::VectorXd mirrored_into_box(Eigen::VectorXd y, const Bounds& bounds);

}  // namespace safeprio::optimize
