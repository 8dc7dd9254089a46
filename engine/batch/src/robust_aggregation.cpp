#include "safeprio/engine/batch/robust_aggregation.hpp"

#include "safeprio/engine/batch/rollout_problem.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace safeprio::engine {

double aggregate_fitness(std::vector<double> fitness, FitnessAggregation how, double level) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (fitness.empty()) return nan;
  for (double phi : fitness)
    if (std::isnan(phi)) return nan;
  const std::size_t n = fitness.size();
  if (how == FitnessAggregation::kMean) {
    double sum = 0.0;
    for (double phi : fitness) sum += phi;  // rollout order: the same sum for any schedule
    return sum / static_cast<double>(n);
  }
  std::sort(fitness.begin(), fitness.end());
  // The 1e-12 keeps a product such as 0.7 · 10 = 7.000000000000001 at 7.
  const std::size_t tail =
      std::clamp<std::size_t>(static_cast<std::size_t>(std::ceil(level * static_cast<double>(n) - 1e-12)), 1, n);
  if (how == FitnessAggregation::kQuantile) return fitness[tail - 1];
  double sum = 0.0;
  for (std::size_t i = 0; i < tail; ++i) sum += fitness[i];
  return sum / static_cast<double>(tail);
}

optimize::Evaluation aggregate_rollouts(const std::vector<RolloutResult>& results, int rollouts,
                                        FitnessAggregation how, double level, optimize::EvaluationMode mode) {
  optimize::Evaluation e;
  bool all_computed = !results.empty() && static_cast<int>(results.size()) == rollouts;
  bool feasible = true;
  std::vector<double> fitness;
  e.rollouts = static_cast<int>(results.size());
  e.unsafe_rollouts = 0;
  for (std::size_t k = 0; k < results.size(); ++k) {
    const RolloutResult& r = results[k];
    // Unsafe by the one definition (optimize::Evaluation::unsafe), per rollout.
    e.unsafe_rollouts += (!r.feasible() || !r.status.empty()) ? 1 : 0;
    if (k == 0) {
      e.g = r.constraints;
    } else {
      for (std::size_t i = 0; i < e.g.size(); ++i) {
        if (std::isnan(e.g[i])) continue;
        if (std::isnan(r.constraints[i]) || r.constraints[i] > e.g[i]) e.g[i] = r.constraints[i];
      }
    }
    if (e.status.empty() && !r.status.empty()) e.status = "rollout " + std::to_string(k) + ": " + r.status;
    all_computed = all_computed && r.fitness_computed;
    feasible = feasible && r.feasible();
    fitness.push_back(r.fitness);
  }
  e.objective_evaluated = all_computed && !(optimize::constraints_first(mode) && !feasible);
  e.f = e.objective_evaluated ? objective_from_fitness(aggregate_fitness(fitness, how, level))
                              : std::numeric_limits<double>::quiet_NaN();
  return e;
}

}  // namespace safeprio::engine
