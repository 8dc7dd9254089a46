#include "safeprio/optimize/safe_exploration.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace safeprio::optimize {

void GaussianProcess::fit(const Eigen::MatrixXd& points, const Eigen::VectorXd& values, const GpHyperparameters& h) {
  if (points.rows() == 0) throw std::invalid_argument("GaussianProcess::fit: no point");
  if (values.size() != points.rows())
    throw std::invalid_argument("GaussianProcess::fit: " + std::to_string(points.rows()) + " points but " +
                                std::to_string(values.size()) + " values");
  auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  if (!positive(h.signal_variance) || !positive(h.length_scale) || !(h.noise_variance >= 0.0) ||
      !std::isfinite(h.noise_variance) || !std::isfinite(h.prior_mean))
    throw std::invalid_argument("GaussianProcess::fit: hyperparameters must be finite, variance and length scale > 0");
  points_ = points;
  hyper_ = h;
  const Eigen::Index n = points.rows();
  Eigen::MatrixXd k(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    k(i, i) = h.signal_variance + h.noise_variance;
    for (Eigen::Index j = 0; j < i; ++j) {
      const double d2 = (points.row(i) - points.row(j)).squaredNorm();
      k(i, j) = k(j, i) = h.signal_variance * std::exp(-0.5 * d2 / (h.length_scale * h.length_scale));
    }
  }
  llt_.compute(k);
  if (llt_.info() != Eigen::Success)
    throw std::invalid_argument("GaussianProcess::fit: the kernel matrix is not positive definite");
  const Eigen::VectorXd centred = values.array() - h.prior_mean;
  alpha_ = llt_.solve(centred);
  const Eigen::MatrixXd l = llt_.matrixL();
  log_likelihood_ = -0.5 * centred.dot(alpha_) - l.diagonal().array().log().sum() -
                    0.5 * static_cast<double>(n) * std::log(2.0 * std::numbers::pi);
}

Eigen::VectorXd GaussianProcess::kernel_column(const Eigen::VectorXd& x) const {
  Eigen::VectorXd k(points_.rows());
  const double inv = 1.0 / (hyper_.length_scale * hyper_.length_scale);
  for (Eigen::Index i = 0; i < points_.rows(); ++i)
    k[i] = hyper_.signal_variance * std::exp(-0.5 * (points_.row(i).transpose() - x).squaredNorm() * inv);
  return k;
}

double GaussianProcess::mean(const Eigen::VectorXd& x) const { return hyper_.prior_mean + kernel_column(x).dot(alpha_); }

double GaussianProcess::variance(const Eigen::VectorXd& x) const {
  const Eigen::VectorXd k = kernel_column(x);
  return std::max(0.0, hyper_.signal_variance - k.dot(llt_.solve(k)));
}

Eigen::VectorXd GaussianProcess::mean_gradient(const Eigen::VectorXd& x) const {
  // ∂k(x, x_i)/∂x = k(x, x_i) (x_i − x) / ℓ².
  const Eigen::VectorXd k = kernel_column(x);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(x.size());
  for (Eigen::Index i = 0; i < points_.rows(); ++i) g += (alpha_[i] * k[i]) * (points_.row(i).transpose() - x);
  return g / (hyper_.length_scale * hyper_.length_scale);
}

double lipschitz_estimate(const GaussianProcess& gp, const std::vector<Eigen::VectorXd>& points) {
  double l = 0.0;
  for (const auto& x : points) l = std::max(l, gp.mean_gradient(x).norm());
  return l;
}

Eigen::VectorXd project_into_balls(const Eigen::VectorXd& x, const std::vector<SafeBall>& balls, int* ball) {
  if (balls.empty()) throw std::invalid_argument("project_into_balls: no safe ball");
  constexpr double kInside = 1.0 - 1e-12;
  double best = std::numeric_limits<double>::infinity();
  int best_index = -1;
  for (std::size_t b = 0; b < balls.size(); ++b) {
    const double d = (x - balls[b].center).norm();
    if (d <= balls[b].radius * kInside) {
      if (ball) *ball = static_cast<int>(b);
      return x;
    }
    const double gap = d - balls[b].radius;  // distance from x to the ball
    if (gap < best) {
      best = gap;
      best_index = static_cast<int>(b);
    }
  }
  const SafeBall& nearest = balls[static_cast<std::size_t>(best_index)];
  if (ball) *ball = best_index;
  const Eigen::VectorXd step = x - nearest.center;
  const double d = step.norm();
  if (!(d > 0.0) || !(nearest.radius > 0.0)) return nearest.center;
  return nearest.center + (nearest.radius * kInside / d) * step;
}

}  // namespace safeprio::optimize
