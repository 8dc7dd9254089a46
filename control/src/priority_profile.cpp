#include "safeprio/control/priority_profile.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace safeprio::control {

double authors_sigmoid(double r) {
  constexpr double kShift = 6.0;
  return 1.0 / (1.0 + std::exp(-(r - kShift))) - 1.0 / (1.0 + std::exp(kShift));
}

double default_rbf_width_s(int n_rbf, double duration_s) {
  return n_rbf > 1 ? duration_s / (2.0 * (n_rbf - 1)) : duration_s;
}

PriorityProfile::PriorityProfile(int n_tasks, int n_rbf, double duration_s, double width_s) : n_tasks_(n_tasks) {
  if (n_tasks < 1) throw std::invalid_argument("priority profile: need at least one task");
  if (n_rbf < 1) throw std::invalid_argument("priority profile: n_rbf must be >= 1, got " + std::to_string(n_rbf));
  if (!(duration_s > 0.0) || !std::isfinite(duration_s))
    throw std::invalid_argument("priority profile: duration must be > 0 s");
  width_s_ = width_s > 0.0 ? width_s : default_rbf_width_s(n_rbf, duration_s);
  centres_s_.resize(n_rbf);
  for (int k = 0; k < n_rbf; ++k) centres_s_(k) = n_rbf > 1 ? k * duration_s / (n_rbf - 1) : 0.0;
  params_ = Eigen::VectorXd::Zero(parameter_count());
  zero_task_.assign(static_cast<std::size_t>(n_tasks), 1);
  basis_.resize(n_rbf);
}

void PriorityProfile::set_parameters(const Eigen::VectorXd& params) {
  if (params.size() != parameter_count())
    throw std::invalid_argument("priority profile: expected " + std::to_string(parameter_count()) +
                                " parameters, got " + std::to_string(params.size()));
  if (!params.allFinite()) throw std::invalid_argument("priority profile: parameters must be finite");
  params_ = params;
  const int n_r = rbf_count();
  for (int i = 0; i < n_tasks_; ++i)
    zero_task_[static_cast<std::size_t>(i)] = (params_.segment(i * n_r, n_r).array() == 0.0).all() ? 1 : 0;
}

void PriorityProfile::basis(double t_s, Eigen::Ref<Eigen::VectorXd> weights) const {
  // Shift the exponents by the nearest centre's so the largest term is 1: far
  // from every centre (or with a narrow width) the raw Gaussians underflow.
  double min_d2 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < centres_s_.size(); ++k) {
    const double d = (t_s - centres_s_(k)) / width_s_;
    weights(k) = d * d;
    min_d2 = std::min(min_d2, weights(k));
  }
  double sum = 0.0;
  for (int k = 0; k < weights.size(); ++k) {
    weights(k) = std::exp(-0.5 * (weights(k) - min_d2));
    sum += weights(k);
  }
  weights /= sum;
}

void PriorityProfile::blend(Eigen::Ref<Eigen::VectorXd> alpha) const {
  const int n_r = rbf_count();
  for (int i = 0; i < n_tasks_; ++i)
    alpha(i) = zero_task_[static_cast<std::size_t>(i)] ? alpha_at_zero_
                                                       : authors_sigmoid(params_.segment(i * n_r, n_r).dot(basis_));
}

void PriorityProfile::evaluate(double t_s, Eigen::Ref<Eigen::VectorXd> alpha) {
  basis(t_s, basis_);
  blend(alpha);
}

void PriorityProfile::set_time_grid(int steps, double dt_s) {
  if (steps < 0 || !(dt_s > 0.0) || !std::isfinite(dt_s))
    throw std::invalid_argument("priority profile: the time grid needs steps >= 0 and dt > 0");
  grid_dt_s_ = dt_s;
  if (static_cast<long>(steps) * rbf_count() > kMostGridValues) {
    grid_basis_.resize(0, 0);
    return;
  }
  grid_basis_.resize(rbf_count(), steps);
  for (int k = 0; k < steps; ++k) basis(k * dt_s, grid_basis_.col(k));
}

void PriorityProfile::evaluate_step(int k, Eigen::Ref<Eigen::VectorXd> alpha) {
  if (k >= 0 && k < grid_basis_.cols()) {
    // A copy into the scratch vector keeps the dot product's operands (and so
    // its summation order) those of evaluate.
    basis_ = grid_basis_.col(k);
    blend(alpha);
  } else {
    evaluate(k * grid_dt_s_, alpha);
  }
}

}  // namespace safeprio::control
