#include "safeprio/optimize/problem.hpp"

#include <cmath>

namespace safeprio::optimize {

bool Bounds::contains(const Eigen::VectorXd& x) const {
  return x.size() == lower.size() && (x.array() >= lower.array()).all() &&
         (x.array() <= upper.array()).all();
}

double Evaluation::violation() const {
  double sum = 0.0;
  for (double gj : g) sum += std::isnan(gj) ? std::numeric_limits<double>::infinity() : std::max(0.0, gj);
  return sum;
}

int Evaluation::violated_count(double tol) const {
  int count = 0;
  for (double gj : g) count += (std::isnan(gj) || gj > tol) ? 1 : 0;
  return count;
}

bool Evaluation::feasible(double tol) const { return violated_count(tol) == 0; }

}  // namespace safeprio::optimize
