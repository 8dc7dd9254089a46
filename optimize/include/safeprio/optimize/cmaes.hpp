// (μ/μ_w, λ)-CMA-ES (Hansen's tutorial, 2016 defaults; docs/PAPER.md §3.1) with
// the constraint handling as a policy that turns a generation's evaluations
// into ranking values:
//   "cmaes"           ObjectivePolicy: rank on f alone (unconstrained problems);
//   "cmaes-vanilla"   VanillaPenalty: f + Σ r max(0, g)² + an offset when violated (paper III-B);
//   "cmaes-adaptive"  AdaptivePenalty: Collange et al.'s adaptive weights (paper III-C, Eq. 3).
// Every method still reports the best FEASIBLE point in result(), judged on
// the true f and g, never on the penalized value.
//
// Box bounds: the search distribution lives in an unbounded genotype space and
// each coordinate is mapped into its interval by a periodic, piecewise linear-
// quadratic transformation (identity in the interior, C¹, reaching the bound
// with zero slope; the boundary handling of Hansen's pycma). So every
// candidate ask() returns lies in the box, points on a bound are reachable,
// and no evaluation is wasted. mean() is the image of the distribution mean.
//
// Stop reasons: "max_evaluations" (the budget is never exceeded: a generation
// that would not fit is not started), "f_target", "tol_fun" (best-f range over
// the last 10 + ⌈30n/λ⌉ generations and this generation's f values < tol_fun),
// "tol_x" (σ·max(√diag C, |p_c|) < tol_x), "condition_number" (cond C > 1e14),
// "no_effect_axis", "no_effect_coordinate".
#pragma once

#include "safeprio/optimize/optimizer.hpp"

#include <limits>
#include <memory>

namespace safeprio::optimize {

/// Strategy parameters; options keys in brackets.
struct CmaesParams {
  int n = 0;
  int lambda = 0;          ///< population, 4 + ⌊3 ln n⌋ ["lambda"]
  int mu = 0;              ///< parents, ⌊λ/2⌋
  Eigen::VectorXd weights; ///< positive recombination weights, normalised to sum 1
  double mu_eff = 0;
  double c_sigma = 0, d_sigma = 0, c_c = 0, c_1 = 0, c_mu = 0;
  double chi_n = 0;        ///< E‖N(0, I)‖ ≈ √n (1 − 1/(4n) + 1/(21n²))
  double sigma0 = 1.0;     ///< initial σ; C₀ = diag(initial_step²) ["sigma0"]
  double tol_fun = 1e-12;  ///< ["tol_fun"]
  double tol_x_relative = 1e-12;  ///< tol_x = this × max(initial_step) ["tol_x_relative"]
  double max_condition = 1e14;    ///< ["max_condition"]
  double f_target = -std::numeric_limits<double>::infinity();  ///< on the best feasible f ["f_target"]

  /// Hansen's defaults for dimension n (and population λ, 0 = default).
  static CmaesParams defaults(int n, int lambda = 0);
};

/// Turns one generation's evaluations into the values CMA-ES ranks (lower is
/// better). Policies may adapt between generations; their state is part of the
/// optimizer's state.
class ConstraintPolicy {
 public:
  virtual ~ConstraintPolicy() = default;
  /// `out` has evaluations.size() entries on return.
  virtual void rank_values(const std::vector<Evaluation>& evaluations, std::vector<double>& out) = 0;
  virtual std::vector<std::pair<std::string, double>> diagnostics() const { return {}; }
  virtual nlohmann::json state() const { return nlohmann::json::object(); }
  virtual void set_state(const nlohmann::json&) {}
};

/// Ranks on f; a non-finite or missing f ranks last.
std::unique_ptr<ConstraintPolicy> make_objective_policy();

/// l = Σ_i r max(0, g_i)² + offset·[any g_i > 0]. Options: "penalty_weight"
/// (r, default 1) and "violation_offset" (default 100 × constraint count, the
/// authors' code: it adds 100 per constraint to any violated candidate).
std::unique_ptr<ConstraintPolicy> make_vanilla_penalty(const OptimizerSettings& settings);

/// Collange et al.: l = Σ_i w_i [γ_i⁺]², γ_i = (g_i + ε)/ε, weights adapted after
/// each generation by w_i ← w_i exp(p_target − r_i^feas), p_target = (1/(λ n))^{1/D},
/// D = #constraints whose feasible share averaged over the last n + 2
/// generations is < 1 (with D = 0, p_target = 0). Options: "epsilon" (default
/// 0.01, the authors' value for analytic problems; 0.001 for robots) and
/// "initial_weight" (default 100).
std::unique_ptr<ConstraintPolicy> make_adaptive_penalty(const OptimizerSettings& settings, int lambda);

/// A CMA-ES ranking with `policy` (the registry builds the three named variants).
std::unique_ptr<Optimizer> make_cmaes(const OptimizerSettings& settings, const std::string& name,
                                      std::unique_ptr<ConstraintPolicy> policy);

}  // namespace safeprio::optimize
