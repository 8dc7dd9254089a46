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

#include <algorithm>
#include <memory>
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

/// The part of a GP that depends on the inputs only: the Cholesky factor of
/// the correlation matrix R̃ = R + δ I, R_ab = exp(−‖a − b‖² / (2ℓ²)),
/// δ = noise variance / signal variance. Several outputs observed at the same
/// points with the same ℓ and δ share it (one factorization for all the
/// safety functions of a generation).
class GpCorrelation {
 public:
  /// Throws std::invalid_argument for no point, ℓ <= 0, δ < 0 or a matrix
  /// that is not positive definite.
  GpCorrelation(const Eigen::MatrixXd& points, double length_scale, double noise_ratio);
  const Eigen::MatrixXd& points() const { return points_; }
  double length_scale() const { return length_scale_; }
  double noise_ratio() const { return noise_ratio_; }
  /// r(x): the correlations of x with the points.
  Eigen::VectorXd column(const Eigen::VectorXd& x) const;
  /// r(x)ᵀ R̃⁻¹ r(x), the share of the prior variance the data explain at x.
  double explained(const Eigen::VectorXd& r) const;
  Eigen::VectorXd solve(const Eigen::VectorXd& v) const { return llt_.solve(v); }
  /// diag(R̃⁻¹), for leave-one-out predictions.
  Eigen::VectorXd inverse_diagonal() const;
  /// ½ log det R̃.
  double half_log_det() const { return half_log_det_; }

 private:
  Eigen::MatrixXd points_;
  double length_scale_ = 1.0;
  double noise_ratio_ = 0.0;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  double half_log_det_ = 0.0;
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
  /// The same on a shared correlation (its δ is the noise ratio).
  void fit(std::shared_ptr<const GpCorrelation> correlation, const Eigen::VectorXd& values, double signal_variance,
           double prior_mean);
  /// Maximum likelihood for the prior mean and the signal variance at the
  /// correlation's ℓ and δ (closed forms, Rasmussen & Williams 2006 §2.7 and
  /// §5.4): m̂ = 1ᵀR̃⁻¹y / 1ᵀR̃⁻¹1, ŝ² = (y − m̂)ᵀR̃⁻¹(y − m̂) / n; the log
  /// likelihood is the profile one at (m̂, ŝ²). Throws std::invalid_argument
  /// for mismatching sizes or values that do not vary (ŝ² = 0).
  void fit_max_likelihood(std::shared_ptr<const GpCorrelation> correlation, const Eigen::VectorXd& values);
  double mean(const Eigen::VectorXd& x) const { return mean_of(correlation_->column(x)); }
  double variance(const Eigen::VectorXd& x) const {
    return variance_of(correlation_->explained(correlation_->column(x)));
  }
  /// μ and σ² from the correlation column r(x) and rᵀR̃⁻¹r (computed once
  /// for all the GPs sharing a correlation).
  double mean_of(const Eigen::VectorXd& r) const { return hyper_.prior_mean + r.dot(beta_); }
  double variance_of(double explained) const { return hyper_.signal_variance * std::max(0.0, 1.0 - explained); }
  Eigen::VectorXd mean_gradient(const Eigen::VectorXd& x) const;
  /// The leave-one-out residuals y_i − μ_{−i}(x_i) over their predicted
  /// standard deviations (Rasmussen & Williams 2006 eq. 5.12, closed forms
  /// from R̃⁻¹); `inverse_diagonal` is the correlation's diag(R̃⁻¹). For a
  /// calibrated GP their mean square is about 1.
  Eigen::VectorXd loo_standardized_residuals(const Eigen::VectorXd& inverse_diagonal) const;
  /// log p(y | points, hyper), for choosing the length scale.
  double log_marginal_likelihood() const { return log_likelihood_; }
  int size() const { return correlation_ ? static_cast<int>(correlation_->points().rows()) : 0; }
  const GpHyperparameters& hyperparameters() const { return hyper_; }
  const GpCorrelation* correlation() const { return correlation_.get(); }

 private:
  void set(std::shared_ptr<const GpCorrelation> correlation, const Eigen::VectorXd& values, double signal_variance,
           double prior_mean);

  std::shared_ptr<const GpCorrelation> correlation_;
  Eigen::VectorXd beta_;  // R̃⁻¹ (y − m)
  GpHyperparameters hyper_;
  double log_likelihood_ = 0.0;
};

/// Safe CMA-ES's Lipschitz estimate: the largest ‖∇μ(x)‖ over `points` (0 when empty).
double lipschitz_estimate(const GaussianProcess& gp, const std::vector<Eigen::VectorXd>& points);

/// The correlation 1 − ρ that two points at the data's median distance must
/// stay below for a length scale to resolve the data:
/// 1 − exp(−d²/(2ℓ²)) ≈ d²/(2ℓ²) ≥ ρ = 10⁻⁴, four orders of magnitude above
/// the GPs' noise ratio of 10⁻⁸.
inline constexpr double kResolvedCorrelationGap = 1e-4;

/// The length scales the GPs of safe-trust choose from by maximum
/// likelihood: {½, 1, 2} × ℓ₀ with ℓ₀ = min(`largest`, d_med / √(2ρ)),
/// d_med the median of the off-diagonal `distances` (the data's pairwise
/// distances) and ρ = kResolvedCorrelationGap; ℓ₀ = `largest` when there are
/// fewer than two points or d_med = 0. A length scale much longer than the
/// data's spread makes every correlation 1 to within the noise ratio, and the
/// GP's mean is then flattened: its gradient, and the Lipschitz estimate taken
/// from it, fall below the data's slope (docs/SAFE_LEARNING.md, "The length
/// scales follow the data").
std::vector<double> gp_length_scales(const Eigen::MatrixXd& distances, double largest);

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

/// The Lipschitz certificate constraint by constraint: true when for every
/// constraint j with L_j > 0 some ball's centre s has L_j ‖v − s‖ <= m_j(s),
/// m_j(s) = margins(ball, j) >= 0 the margin −h_j(s) of the safe point s. If
/// every h_j is L_j-Lipschitz, h_j(v) <= min_s h_j(s) + L_j ‖v − s‖ <= 0 then:
/// this is the whole set the Lipschitz bounds certify, of which the union of
/// balls of radius min_j m_j(s) / L_j (the balls' radii are not read) is a
/// part. False when no constraint has a slope (nothing is then known) or
/// there is no ball. Throws std::invalid_argument when margins is not
/// balls × lipschitz.size().
bool lipschitz_certified(const Eigen::VectorXd& v, const std::vector<SafeBall>& balls, const Eigen::MatrixXd& margins,
                         const Eigen::VectorXd& lipschitz);

/// One constraint of lipschitz_certified: true when some ball b has
/// l · distances[b] <= margins(b, j) (to round-off inside, as
/// project_into_balls), distances[b] the distance of the point to ball b's
/// centre, l > 0 constraint j's constant. No check of the sizes.
bool lipschitz_covers(const Eigen::VectorXd& distances, const Eigen::MatrixXd& margins, Eigen::Index j, double l);

/// Local Lipschitz constants (safe-trust's option "local_lipschitz",
/// docs/SAFE_LEARNING.md): per ball b (an evaluated safe point s_b) and
/// constraint j a constant L_j(s_b) estimated from the evidence in the ball's
/// neighbourhood B(s_b, R_b) only, valid (by assumption) on that ball alone.
/// reach_b = R_b = reach_factor · (distance from s_b to its k-th nearest data
/// point), 0 when fewer than k data points lie at a positive distance (then
/// the ball has no local constant: the global one alone). Evidence: the
/// observed slopes of the pairs of points of B(s_b, R_b) ∪ {s_b} (a safe, b
/// any: |h_b − h_a| / ‖u_b − u_a‖ for two safe points, the rise
/// max(0, h_b − h_a) / ‖u_b − u_a‖ towards an unsafe one) and the GP mean's
/// gradient norms at the gradient points inside B(s_b, R_b);
/// L_j(s_b) = max(that, floor · L_j) with L_j the global estimate (0 where
/// L_j = 0: the constraint has no slope and is ignored).
struct LocalLipschitz {
  Eigen::MatrixXd constants;  ///< balls × constraints, L_j(s_b)
  Eigen::VectorXd reach;      ///< per ball, R_b; 0: none
};

/// The Euclidean distances between the rows of `points` (points × points).
Eigen::MatrixXd pairwise_distances(const Eigen::MatrixXd& points);

/// Computes LocalLipschitz for `balls` (centres s_b; their values h_j(s_b) =
/// −margins(b, j)) from the data `points` (rows, u-space) with `values`
/// (points × constraints, g_j) and `safe` flags, and the GP mean's gradient
/// norms `gradient_norms` (rows × constraints) at `gradient_points` (rows).
/// Throws std::invalid_argument for mismatching sizes, k < 1, reach_factor
/// < 1 or floor outside (0, 1].
LocalLipschitz local_lipschitz_constants(const std::vector<SafeBall>& balls, const Eigen::MatrixXd& margins,
                                         const Eigen::MatrixXd& points, const Eigen::MatrixXd& values,
                                         const std::vector<bool>& safe, const Eigen::MatrixXd& gradient_points,
                                         const Eigen::MatrixXd& gradient_norms, const Eigen::VectorXd& lipschitz,
                                         int k, double reach_factor, double floor);

/// The same with the data's pairwise distances given (`distances`, points ×
/// points, e.g. the ones the caller computed for the global constants), so
/// that they are not computed again. Throws std::invalid_argument as above,
/// and when `distances` is not points × points.
LocalLipschitz local_lipschitz_constants(const std::vector<SafeBall>& balls, const Eigen::MatrixXd& margins,
                                         const Eigen::MatrixXd& points, const Eigen::MatrixXd& distances,
                                         const Eigen::MatrixXd& values, const std::vector<bool>& safe,
                                         const Eigen::MatrixXd& gradient_points, const Eigen::MatrixXd& gradient_norms,
                                         const Eigen::VectorXd& lipschitz, int k, double reach_factor, double floor);

/// The certificate of lipschitz_certified with local constants as well: v is
/// certified when for every constraint j with L_j > 0 some ball b has
/// L_j ‖v − s_b‖ <= m_j(s_b), or ‖v − s_b‖ <= R_b and
/// L_j(s_b) ‖v − s_b‖ <= m_j(s_b). Sound when every h_j is L_j-Lipschitz and
/// L_j(s_b)-Lipschitz on B(s_b, R_b). Throws std::invalid_argument for
/// mismatching sizes.
bool local_lipschitz_certified(const Eigen::VectorXd& v, const std::vector<SafeBall>& balls,
                               const Eigen::MatrixXd& margins, const Eigen::VectorXd& lipschitz,
                               const LocalLipschitz& local);

/// A directional bound on a safety function's rise (safe-trust's
/// directional certificate, docs/SAFE_LEARNING.md): if every gradient of h on
/// the segment from s to s + d lies in the ellipsoid
/// E = {g : (g − g₀)ᵀ H⁻¹ (g − g₀) <= 1}, H = RᵀR, then by the mean value
/// theorem h(s + d) − h(s) <= max_{g ∈ E} gᵀd = g₀ᵀd + ‖R d‖. A margin that
/// rises steeply along few directions and is flat along the others has a
/// thin E, and the bound allows long steps along the flat directions and
/// along those where h falls. An empty `root` means no bound (infinite).
struct DirectionalBound {
  Eigen::VectorXd center;  ///< g₀
  Eigen::MatrixXd root;    ///< R, H = RᵀR
  bool empty() const { return root.size() == 0; }
  double rise(const Eigen::VectorXd& d) const { return center.dot(d) + (root * d).norm(); }
};

/// Fits E to the evidence of one safety function in the model's coordinates:
/// `gradients` (rows, e.g. the GP mean's gradient at the data and probes) and
/// the observed differences of `values` between the rows of `points` (a pair
/// (a, b) with a safe: by the mean value theorem some gradient on the segment
/// has gᵀ(u_b − u_a) = h_b − h_a; when b is unsafe its value is only a lower
/// bound on h there, so only the rise is required). g₀ = the mean gradient,
/// S = their covariance, A = S + (tr S / n) I (no direction is assumed
/// flatter than the average spread; plus 1e-12 of the scale against a
/// singular A), and H = c A with the smallest c for which E contains every
/// gradient and explains every difference: c = max(max_k (g_k − g₀)ᵀ A⁻¹
/// (g_k − g₀), max_pairs r² / ΔᵀAΔ), r = h_b − h_a − g₀ᵀΔ (|r| for two safe
/// points, max(0, r) else). Throws std::invalid_argument for no gradient or
/// mismatching sizes.
DirectionalBound fit_directional_bound(const Eigen::MatrixXd& gradients, const Eigen::MatrixXd& points,
                                       const Eigen::VectorXd& values, const std::vector<bool>& safe);

/// The Lipschitz certificate of lipschitz_certified, tightened constraint by
/// constraint by a directional bound: v is certified when for every
/// constraint j with L_j > 0 some ball's centre s has
/// min(L_j ‖v − s‖, rise_j(v − s)) <= m_j(s) (rise_j from bounds[j], L_j
/// alone when it is empty). Sound when every gradient of h_j lies in the
/// ball of radius L_j and in E_j (the support function of their
/// intersection is at most the minimum). The balls' centres are transformed
/// once at construction, so a check costs O(n² m + n m balls).
class DirectionalCertificate {
 public:
  /// Throws std::invalid_argument when margins is not balls × lipschitz.size()
  /// or bounds is neither empty nor of lipschitz.size().
  DirectionalCertificate(const std::vector<SafeBall>& balls, const Eigen::MatrixXd& margins,
                         const Eigen::VectorXd& lipschitz, const std::vector<DirectionalBound>& bounds);
  bool certified(const Eigen::VectorXd& v) const;

 private:
  std::vector<SafeBall> balls_;
  Eigen::MatrixXd margins_;
  Eigen::VectorXd lipschitz_;
  std::vector<DirectionalBound> bounds_;
  std::vector<Eigen::MatrixXd> root_centers_;  ///< per constraint: R_j s_b, one column per ball
  std::vector<Eigen::VectorXd> center_dots_;   ///< per constraint: g₀_jᵀ s_b
};

}  // namespace safeprio::optimize
