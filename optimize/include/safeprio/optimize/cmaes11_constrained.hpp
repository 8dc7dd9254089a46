// (1+1)-CMA-ES with active covariance update and covariance constrained
// adaptation (Arnold & Hansen, GECCO 2012; paper Sec. III-D; docs/PAPER.md §3.4),
// registered as "cmaes11-constrained".
//
// Constraints first: a candidate violating any constraint costs no objective
// evaluation; it only shrinks the Cholesky factor A along the recent
// directions of that constraint's violations. The parent is feasible at every
// iteration, so the method needs a feasible start: its first ask() returns x0
// and tell() throws std::invalid_argument when x0 is told as infeasible.
//
// Box bounds are treated as 2n extra constraints that cost nothing to check:
// ask() rejects a sample outside the box internally (with the same constraint
// update of A, one vector v per bound) and draws again, so every candidate it
// returns lies in the box and only those count as evaluations. After
// max_box_resamples rejections in a row ask() returns the parent itself (a
// wasted but harmless evaluation) and stop() reports "box_resampling_exhausted".
//
// A and A⁻¹ are both kept, each updated in O(n²) per rank-one change
// (Sherman–Morrison); nothing is inverted or factorized inside the loop.
// diagnostics() reports "inverse_residual" = max|A·A⁻¹ − I| to monitor drift.
//
// Stop reasons: "max_evaluations", "f_target", "tol_x" (σ·max std < tol_x),
// "stall" (no relative improvement > tol_fun in stall_iterations feasible samples),
// "degenerate_covariance" (a rank-one update would make A singular or
// non-finite), "box_resampling_exhausted".
#pragma once

#include "safeprio/optimize/optimizer.hpp"

#include <limits>

namespace safeprio::optimize {

/// Parameters; each overridable through OptimizerSettings::options under the
/// key in brackets.
struct Cmaes11Params {
  int n = 0;
  double d = 0;           ///< step-size damping, 1 + n/2 ["d"]
  double c = 0;           ///< search path rate, 2/(n+2) ["c"]
  double c_p = 0;         ///< success probability rate, 1/12 ["c_p"]
  double p_target = 0;    ///< target success probability, 2/11 ["p_target"]
  double c_plus = 0;      ///< covariance learning rate, 2/(n²+6) ["c_plus"]
  double c_minus = 0;     ///< active (negative) update rate, 0.4/(n^1.6+1) ["c_minus"]
  double c_c = 0;         ///< constraint vector rate, 1/(n+2) ["c_c"]
  double beta = 0;        ///< constraint shrink factor, 0.1/(n+2) ["beta"]
  double sigma0 = 1.0;    ///< initial σ; A₀ = diag(initial_step) ["sigma0"]
  double tol_x_relative = 1e-12;  ///< tol_x = this × max(initial_step) ["tol_x_relative"]
  double tol_fun = 1e-12;         ///< relative improvement that resets the stall counter ["tol_fun"]
  long stall_iterations = 0;      ///< feasible samples; default 200 + 50 n ["stall_iterations"]
  long max_box_resamples = 100000;  ///< ["max_box_resamples"]
  double f_target = -std::numeric_limits<double>::infinity();  ///< stop once best f <= this ["f_target"]

  /// docs/PAPER.md §3.4 defaults for dimension n.
  static Cmaes11Params defaults(int n);
  /// defaults(n) with settings.options applied; rejects unknown keys.
  static Cmaes11Params from_settings(const OptimizerSettings& settings);
};

}  // namespace safeprio::optimize
