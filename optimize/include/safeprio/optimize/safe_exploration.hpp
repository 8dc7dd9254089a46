// The pieces of safe exploration (docs/SAFE_LEARNING.md): Gaussian-process
// regression of a safety function, a Lipschitz estimate from the GP mean's
// gradient, and the projection of a sample into the union of balls around
// evaluated safe points (Uchida, Hamano, Nomura, Saito, Shirakawa, "CMA-ES for
// Safe Optimization", GECCO 2024, arXiv 2405.10534).
//
// The methods built on them ("safe-cmaes", "safe-trust") are registered like
// the others (optimizer.hpp); these functions are public so that tests can
// check each one against hand-computed cases.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <vector>

namespace safeprio::optimize {

/// Hyperparameters of a GP with a squared-exponential kernel
/// k(a, b) = signal_variance · exp(−‖a − b‖² / (2 length_scale²)), a constant
/// prior mean and Gaussian observation noise.
struct GpHyperparameters {
  double signal_variance = 1.0;
  double length_scale = 1.0;
  double noise_variance = 1e-10;
  double prior_mean = 0.0;
};

/// GP regression (Rasmussen & Williams 2006, Alg. 2.1): posterior mean
/// μ(x) = m + k(x)ᵀ (K + s_n² I)⁻¹ (y − m), posterior variance of the latent
/// function k(x, x) − k(x)ᵀ (K + s_n² I)⁻¹ k(x), and the mean's gradient.
class GaussianProcess {
 public:
  /// Rows of `points` are the inputs, `values` their observations. Throws
  /// std::invalid_argument for no point, mismatching sizes or a
  /// non-positive or non-finite hyperparameter.
  void fit(const Eigen::MatrixXd& points, const Eigen::VectorXd& values, const GpHyperparameters& hyper);
  double mean(const Eigen::VectorXd& x) const;
  double variance(const Eigen::VectorXd& x) const;
  Eigen::VectorXd mean_gradient(const Eigen::VectorXd& x) const;
  /// log p(y | points, hyper), for choosing the length scale.
  double log_marginal_likelihood() const { return log_likelihood_; }
  int size() const { return static_cast<int>(points_.rows()); }

 private:
  Eigen::VectorXd kernel_column(const Eigen::VectorXd& x) const;

  Eigen::MatrixXd points_;
  Eigen::VectorXd alpha_;  // (K + s_n² I)⁻¹ (y − m)
  Eigen::LLT<Eigen::MatrixXd> llt_;
  GpHyperparameters hyper_;
  double log_likelihood_ = 0.0;
};

/// Safe CMA-ES's Lipschitz estimate: the largest ‖∇μ(x)‖ over `points` (0 when empty).
double lipschitz_estimate(const GaussianProcess& gp, const std::vector<Eigen::VectorXd>& points);

/// A ball of points certified safe: centre an evaluated safe point, radius its
/// margin over the Lipschitz constant.
struct SafeBall {
  Eigen::VectorXd center;
  double radius = 0.0;
};

/// The point of the union of `balls` nearest to x: x itself when it lies in a
/// ball, else its projection onto the nearest ball (shortened by a relative
/// 1e-12 so that round-off keeps it inside). `ball` (optional) receives the
/// index of the ball it lies in. Throws std::invalid_argument for no ball.
Eigen::VectorXd project_into_balls(const Eigen::VectorXd& x, const std::vector<SafeBall>& balls, int* ball = nullptr);

}  // namespace safeprio::optimize
