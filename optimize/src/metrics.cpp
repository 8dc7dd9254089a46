#include "safeprio/optimize/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace safeprio::optimize {

long settling_step(const std::vector<TracePoint>& trace, double delta) {
  if (trace.empty()) return 0;
  const double final_value = trace.back().f_best;
  const double band = delta * std::abs(final_value);
  // Walk back from the end while rows stay in the band; `!(… <= band)` rejects NaN.
  std::size_t first = trace.size();
  while (first > 0 && std::abs(trace[first - 1].f_best - final_value) <= band) --first;
  // The final row is always inside unless it is NaN, in which case no row settles.
  return first == trace.size() ? trace.back().evaluations : trace[first].evaluations;
}

RunMetrics compute_metrics(const Problem& problem, const OptimizerResult& result,
                           const std::vector<TracePoint>& trace) {
  RunMetrics m;
  const auto x_star = problem.optimum();
  m.m1 = x_star && result.x_best.size() == x_star->size() ? (result.x_best - *x_star).norm()
                                                           : std::numeric_limits<double>::quiet_NaN();
  m.m2 = result.x_best.size() == problem.dimension()
             ? problem.evaluate(result.x_best, EvaluationMode::kFull).violation()
             : std::numeric_limits<double>::infinity();
  m.m3 = settling_step(trace);
  m.m4 = result.f_best;
  return m;
}

bool is_success(double f_best, double violation, double f_star, double feasibility_tolerance, double tol) {
  return violation <= feasibility_tolerance && f_best - f_star <= tol * std::max(1.0, std::abs(f_star));
}

Quartiles quartiles(std::vector<double> values) {
  std::erase_if(values, [](double v) { return std::isnan(v); });
  if (values.empty()) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan, nan};
  }
  std::sort(values.begin(), values.end());
  auto at = [&](double p) {
    const double h = p * static_cast<double>(values.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(h));
    const std::size_t hi = std::min(lo + 1, values.size() - 1);
    return values[lo] + (h - static_cast<double>(lo)) * (values[hi] - values[lo]);
  };
  return {at(0.25), at(0.5), at(0.75)};
}

}  // namespace safeprio::optimize
