#include "log_csv.hpp"

#include "safeprio/engine/batch/rollout_problem.hpp"
#include "safeprio/engine/experiment/experiment.hpp"
#include "safeprio/optimize/text.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace safeprio::engine {
namespace {

using optimize::unsafe_fraction;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Every digit a double needs to read back exactly.
std::string csv_number(double x) { return optimize::format_number(x, 17); }

// This iteration's best candidate: the highest fitness among those with an
// objective, else the least violation.
const optimize::Evaluation& iteration_best(const std::vector<optimize::Evaluation>& evaluations) {
  const optimize::Evaluation* best = &evaluations.front();
  for (const auto& e : evaluations) {
    const bool e_has = e.objective_evaluated && std::isfinite(e.f);
    const bool b_has = best->objective_evaluated && std::isfinite(best->f);
    if ((e_has && !b_has) || (e_has && b_has && e.f < best->f) || (!e_has && !b_has && e.violation() < best->violation()))
      best = &e;
  }
  return *best;
}

}  // namespace

std::string log_header(int dimension) {
  std::string header =
      "rep,iteration,evaluations,objective_evaluations,sigma,axis_ratio,fitness,best_fitness,best_feasible_fitness,"
      "violation,n_violated,unsafe_evaluations,unsafe_fraction,unsafe_violation,rollouts,unsafe_rollouts";
  for (int i = 0; i < dimension; ++i) header += ",mean_" + std::to_string(i);
  for (int i = 0; i < dimension; ++i) header += ",std_" + std::to_string(i);
  return header;
}

double diagnostic(const optimize::Optimizer& optimizer, const std::string& name) {
  for (const auto& [key, value] : optimizer.diagnostics())
    if (key == name) return value;
  return kNaN;
}

void count_evaluations(LogTracker& tracker, const std::vector<optimize::Evaluation>& evaluations) {
  for (const auto& e : evaluations) {
    ++tracker.evaluations;
    if (e.unsafe()) {
      ++tracker.unsafe_evaluations;
      tracker.unsafe_violation += e.violation();
    }
    tracker.rollouts += e.rollouts;
    tracker.unsafe_rollouts += e.unsafe_rollout_count();
    if (!e.objective_evaluated || !std::isfinite(e.f)) continue;
    ++tracker.objective_evaluations;
    const double phi = fitness_from_objective(e.f);
    tracker.best_fitness = std::max(tracker.best_fitness, phi);
    if (e.feasible()) tracker.best_feasible = std::max(tracker.best_feasible, phi);
  }
}

std::string log_row(int rep, int dimension, const LogTracker& tracker, const optimize::Optimizer& optimizer,
                    const std::vector<optimize::Evaluation>& evaluations) {
  const auto& b = iteration_best(evaluations);
  const double fitness = b.objective_evaluated ? fitness_from_objective(b.f) : kNaN;
  auto finite_or_nan = [](double x) { return std::isfinite(x) ? x : kNaN; };
  std::ostringstream log;
  log << rep << ',' << tracker.iteration << ',' << tracker.evaluations << ',' << tracker.objective_evaluations << ','
      << csv_number(diagnostic(optimizer, "sigma")) << ',' << csv_number(diagnostic(optimizer, "axis_ratio")) << ','
      << csv_number(fitness) << ',' << csv_number(finite_or_nan(tracker.best_fitness)) << ','
      << csv_number(finite_or_nan(tracker.best_feasible)) << ',' << csv_number(b.violation()) << ','
      << b.violated_count() << ',' << tracker.unsafe_evaluations << ','
      << csv_number(unsafe_fraction(tracker.unsafe_evaluations, tracker.evaluations)) << ','
      << csv_number(tracker.unsafe_violation) << ',' << tracker.rollouts << ',' << tracker.unsafe_rollouts;
  const Eigen::VectorXd mean = optimizer.mean(), sd = optimizer.standard_deviations();
  // Methods without a search distribution leave these columns NaN.
  for (int i = 0; i < dimension; ++i) log << ',' << csv_number(i < mean.size() ? mean(i) : kNaN);
  for (int i = 0; i < dimension; ++i) log << ',' << csv_number(i < sd.size() ? sd(i) : kNaN);
  log << '\n';
  return log.str();
}

}  // namespace safeprio::engine
