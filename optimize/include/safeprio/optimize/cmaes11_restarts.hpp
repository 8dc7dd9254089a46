// The constrained (1+1)-CMA-ES restarted from its best feasible point with
// BIPOP-style alternating step sizes, registered as "cmaes11-restarts"
// (optimize/src/cmaes11_restarts.cpp describes the method; docs/FIFTH_METHOD.md
// its measurements: it reaches the analytic optima but, so far, does not beat
// cmaes11-constrained on RB1/RB2 at 1000 evaluations).
#pragma once

#include "safeprio/optimize/cmaes11_constrained.hpp"

#include <nlohmann/json.hpp>

#include <limits>

namespace safeprio::optimize {

/// Restart parameters; options keys in brackets. Every other options key is
/// handed to the inner cmaes11-constrained runs (which reject unknown keys).
struct Cmaes11RestartParams {
  double sigma0 = 1.0;              ///< σ of the first and of every large run ["sigma0"]
  double small_sigma_factor = 0.5;  ///< small run k: σ = sigma0 · factor^k ["small_sigma_factor"]
  long patience = 0;                ///< feasible samples without local improvement; default patience_for(p_target) ["patience"]
  double tol_fun = 1e-12;           ///< relative improvement that counts ["tol_fun"]
  double f_target = -std::numeric_limits<double>::infinity();  ///< stop once best feasible f <= this ["f_target"]
  nlohmann::json inner_options = nlohmann::json::object();

  /// ⌈ln 10⁻³ / ln(1 − p_target)⌉: 35 for the (1+1)'s p_target = 2/11.
  static long patience_for(double p_target);
  static Cmaes11RestartParams defaults(int n);
  static Cmaes11RestartParams from_settings(const OptimizerSettings& settings);
  /// Patience of local run `restart`: patience · 2^restart (IPOP's growing effort).
  long local_patience(long restart) const;
  /// σ₀ of local run `restart` (0 = the first run).
  double restart_sigma(long restart) const;
};

}  // namespace safeprio::optimize
