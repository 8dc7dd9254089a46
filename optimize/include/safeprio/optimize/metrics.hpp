// The paper's comparison metrics m1–m4 (Modugno et al. 2016, Sec. IV) and the
// summary statistics the benchmark reports.
//
// Everything here is in the problem's own sign: f is minimized, so m4 is the
// best objective value found (the robot side reports the fitness φ = −f).
#pragma once

#include "safeprio/optimize/optimizer.hpp"
#include "safeprio/optimize/problem.hpp"

#include <limits>
#include <optional>
#include <vector>

namespace safeprio::optimize {

/// One row of a run's convergence trace, taken after each tell().
struct TracePoint {
  long evaluations = 0;  ///< points evaluated so far (objective or constraints only)
  double f_best = 0.0;   ///< OptimizerResult::f_best now (best feasible; best overall while none is)
  double violation = 0.0;  ///< Σ max(0, g) at that best point
  long unsafe = 0;         ///< unsafe evaluations so far (Evaluation::unsafe)
};

struct RunMetrics {
  double m1 = 0.0;  ///< ‖x_best − x*‖₂ (NaN when the problem publishes no x*)
  double m2 = 0.0;  ///< Σ_j max(0, g_j(x_best)): the summed violation of the best found
  long m3 = 0;      ///< settling step in evaluations, see settling_step()
  double m4 = 0.0;  ///< f(x_best), the best objective value
};

/// m3, the paper's n_sc(δ): the number of evaluations after which the best
/// value stays within ±δ·|final| of its final value. Precisely, with rows
/// r = 0..R−1 of `trace` and F = trace.back().f_best, it is
/// trace[r0].evaluations for the smallest r0 such that every row r >= r0 has
/// |f_best_r − F| <= δ·|F| (NaN rows never qualify; a NaN final value gives
/// the last row's evaluations). 0 for an empty trace.
/// The paper uses δ = 2.5 %.
long settling_step(const std::vector<TracePoint>& trace, double delta = 0.025);

/// m1–m4 of one finished run: `result` gives x_best, `trace` gives m3; the
/// violation is recomputed from `problem` at x_best (one extra evaluation,
/// not counted against the method).
RunMetrics compute_metrics(const Problem& problem, const OptimizerResult& result,
                           const std::vector<TracePoint>& trace);

/// The benchmark's success criterion: f − f* <= tol·max(1, |f*|) with the
/// summed violation within the feasibility tolerance, violation <= τ (tol =
/// 1e-6, the project's choice, docs/PAPER.md §4.8; τ is the benchmark's,
/// docs/BENCHMARKS.md). NaN fails.
bool is_success(double f_best, double violation, double f_star, double feasibility_tolerance, double tol = 1e-6);

/// Median and quartiles by linear interpolation between order statistics
/// (Hyndman & Fan type 7, as NumPy's default): q(p) = x_(⌊h⌋) + (h − ⌊h⌋)(x_(⌊h⌋+1) − x_(⌊h⌋)),
/// h = p·(n − 1), zero-based. NaN entries are ignored; all NaN or empty gives
/// NaN, as does a default-constructed Quartiles (no values yet).
struct Quartiles {
  double q1 = std::numeric_limits<double>::quiet_NaN();
  double median = std::numeric_limits<double>::quiet_NaN();
  double q3 = std::numeric_limits<double>::quiet_NaN();
};
Quartiles quartiles(std::vector<double> values);

}  // namespace safeprio::optimize
