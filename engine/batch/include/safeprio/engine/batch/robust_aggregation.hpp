// The K rollouts of one candidate (domain randomization) as one evaluation
// (docs/ROBUSTNESS.md).
#pragma once

#include "safeprio/engine/rollout/rollout.hpp"
#include "safeprio/optimize/problem.hpp"

#include <vector>

namespace safeprio::engine {

/// The fitness of K rollouts as `how` aggregates them (φ is maximized, so
/// quantile and CVaR look at the low tail): the mean; the lower
/// `level`-quantile φ_(⌈level·K⌉) of the sorted values; or the mean of the
/// ⌈level·K⌉ lowest values. NaN when `fitness` is empty or holds a NaN.
double aggregate_fitness(std::vector<double> fitness, FitnessAggregation how, double level);

/// One evaluation from the rollouts run for a candidate (`results`, in
/// rollout order; fewer than `rollouts` when an early stop skipped the
/// rest): every constraint is its worst case over them (NaN if any is NaN),
/// so the candidate is feasible only when every rollout is; the status is
/// the first non-empty one, prefixed "rollout k: "; rollouts and
/// unsafe_rollouts count the rollouts that ran and the unsafe ones among
/// them (a violated constraint value or a status); the objective is
/// −aggregate_fitness, evaluated only when all `rollouts` ran and computed
/// their fitness and, in constraints-first mode, every one is feasible.
optimize::Evaluation aggregate_rollouts(const std::vector<RolloutResult>& results, int rollouts,
                                        FitnessAggregation how, double level, optimize::EvaluationMode mode);

}  // namespace safeprio::engine
