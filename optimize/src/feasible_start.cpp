#include "safeprio/optimize/feasible_start.hpp"

#include <nlopt.hpp>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace safeprio::optimize {
namespace {

struct Projection {
  const Problem* problem;
  Eigen::VectorXd centre;
  Eigen::VectorXd width;
  std::vector<double> margin;
};

// ‖(x − centre) / width‖²: the box-scaled squared distance to the centre.
double scaled_distance(unsigned n, const double* x, double* /*grad*/, void* data) {
  const auto& p = *static_cast<const Projection*>(data);
  const Eigen::Map<const Eigen::VectorXd> xv(x, static_cast<Eigen::Index>(n));
  return ((xv - p.centre).array() / p.width.array()).square().sum();
}

void margin_constraints(unsigned m, double* result, unsigned n, const double* x, double* /*grad*/,
                        void* data) {
  const auto& p = *static_cast<const Projection*>(data);
  const Evaluation e = p.problem->evaluate(
      Eigen::Map<const Eigen::VectorXd>(x, static_cast<Eigen::Index>(n)), EvaluationMode::kConstraintsFirst);
  for (unsigned j = 0; j < m; ++j) result[j] = e.g[j] + p.margin[j];
}

std::optional<Eigen::VectorXd> project(const Problem& problem, const Eigen::VectorXd& centre,
                                       std::vector<double> margin, long max_evaluations) {
  const Bounds box = problem.bounds();
  const auto n = static_cast<unsigned>(problem.dimension());
  Projection data{&problem, centre, box.width(), std::move(margin)};
  nlopt::opt opt(nlopt::LN_COBYLA, n);
  opt.set_lower_bounds(std::vector<double>(box.lower.data(), box.lower.data() + n));
  opt.set_upper_bounds(std::vector<double>(box.upper.data(), box.upper.data() + n));
  const Eigen::VectorXd step = 0.1 * box.width();
  opt.set_initial_step(std::vector<double>(step.data(), step.data() + n));
  opt.set_min_objective(scaled_distance, &data);
  opt.add_inequality_mconstraint(margin_constraints, &data, std::vector<double>(data.margin.size(), 0.0));
  opt.set_xtol_rel(1e-10);
  opt.set_maxeval(static_cast<int>(max_evaluations));
  std::vector<double> x(centre.data(), centre.data() + n);
  double value = 0.0;
  try {
    opt.optimize(x, value);
  } catch (const std::exception&) {
    // NLopt's roundoff and failure codes: keep whatever point it last held.
  }
  // The margins only steer the search inward; what counts is feasibility itself.
  Eigen::VectorXd found = Eigen::Map<const Eigen::VectorXd>(x.data(), n);
  if (!problem.evaluate(found, EvaluationMode::kConstraintsFirst).feasible()) return std::nullopt;
  return found;
}

}  // namespace

std::optional<Eigen::VectorXd> find_feasible_start(const Problem& problem, long max_evaluations) {
  const Bounds box = problem.bounds();
  const Eigen::VectorXd centre = 0.5 * (box.lower + box.upper);
  const Evaluation at_centre = problem.evaluate(centre, EvaluationMode::kConstraintsFirst);
  std::vector<double> margin(at_centre.g.size());
  for (std::size_t j = 0; j < margin.size(); ++j) {
    margin[j] = std::isfinite(at_centre.g[j]) ? 1e-3 * (1.0 + std::abs(at_centre.g[j])) : 1e-3;
  }
  if (auto inside = project(problem, centre, margin, max_evaluations)) return inside;
  return project(problem, centre, std::vector<double>(margin.size(), 0.0), max_evaluations);
}

Eigen::VectorXd feasible_start(const Problem& problem) {
  if (auto published = problem.published_start()) return *published;
  if (auto found = find_feasible_start(problem)) return *found;
  throw std::invalid_argument("problem " + problem.name() +
                              ": no published start and no feasible point found from the box centre");
}

}  // namespace safeprio::optimize
