#include "safeprio/optimize/safe_exploration.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace safeprio::optimize {

GpCorrelation::GpCorrelation(const Eigen::MatrixXd& points, double length_scale, double noise_ratio)
    : points_(points), length_scale_(length_scale), noise_ratio_(noise_ratio) {
  if (points.rows() == 0) throw std::invalid_argument("GaussianProcess::fit: no point");
  if (!(length_scale > 0.0 && std::isfinite(length_scale)) || !(noise_ratio >= 0.0 && std::isfinite(noise_ratio)))
    throw std::invalid_argument("GaussianProcess::fit: hyperparameters must be finite, variance and length scale > 0");
  const Eigen::Index n = points.rows();
  Eigen::MatrixXd r(n, n);
  const double inv = 0.5 / (length_scale * length_scale);
  for (Eigen::Index i = 0; i < n; ++i) {
    r(i, i) = 1.0 + noise_ratio;
    for (Eigen::Index j = 0; j < i; ++j) r(i, j) = r(j, i) = std::exp(-(points.row(i) - points.row(j)).squaredNorm() * inv);
  }
  llt_.compute(r);
  if (llt_.info() != Eigen::Success)
    throw std::invalid_argument("GaussianProcess::fit: the kernel matrix is not positive definite");
  const Eigen::MatrixXd l = llt_.matrixL();
  half_log_det_ = l.diagonal().array().log().sum();
}

Eigen::VectorXd GpCorrelation::column(const Eigen::VectorXd& x) const {
  Eigen::VectorXd r(points_.rows());
  const double inv = 0.5 / (length_scale_ * length_scale_);
  for (Eigen::Index i = 0; i < points_.rows(); ++i) r[i] = std::exp(-(points_.row(i).transpose() - x).squaredNorm() * inv);
  return r;
}

double GpCorrelation::explained(const Eigen::VectorXd& r) const {
  // rᵀ R̃⁻¹ r = ‖L⁻¹ r‖² with R̃ = L Lᵀ.
  return llt_.matrixL().solve(r).squaredNorm();
}

Eigen::VectorXd GpCorrelation::inverse_diagonal() const {
  // R̃⁻¹ = L⁻ᵀ L⁻¹: its diagonal is the column-wise squared norms of L⁻¹.
  const Eigen::Index n = points_.rows();
  const Eigen::MatrixXd l_inv = llt_.matrixL().solve(Eigen::MatrixXd::Identity(n, n));
  return l_inv.colwise().squaredNorm().transpose();
}

void GaussianProcess::fit(const Eigen::MatrixXd& points, const Eigen::VectorXd& values, const GpHyperparameters& h) {
  if (points.rows() == 0) throw std::invalid_argument("GaussianProcess::fit: no point");
  auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  if (!positive(h.signal_variance) || !positive(h.length_scale) || !(h.noise_variance >= 0.0) ||
      !std::isfinite(h.noise_variance) || !std::isfinite(h.prior_mean))
    throw std::invalid_argument("GaussianProcess::fit: hyperparameters must be finite, variance and length scale > 0");
  fit(std::make_shared<const GpCorrelation>(points, h.length_scale, h.noise_variance / h.signal_variance), values,
      h.signal_variance, h.prior_mean);
}

void GaussianProcess::fit(std::shared_ptr<const GpCorrelation> correlation, const Eigen::VectorXd& values,
                          double signal_variance, double prior_mean) {
  if (!(signal_variance > 0.0 && std::isfinite(signal_variance)) || !std::isfinite(prior_mean))
    throw std::invalid_argument("GaussianProcess::fit: hyperparameters must be finite, variance and length scale > 0");
  set(std::move(correlation), values, signal_variance, prior_mean);
}

void GaussianProcess::fit_max_likelihood(std::shared_ptr<const GpCorrelation> correlation,
                                         const Eigen::VectorXd& values) {
  if (values.size() != correlation->points().rows())
    throw std::invalid_argument("GaussianProcess::fit: " + std::to_string(correlation->points().rows()) +
                                " points but " + std::to_string(values.size()) + " values");
  const Eigen::VectorXd ones_solved = correlation->solve(Eigen::VectorXd::Ones(values.size()));
  const double prior_mean = ones_solved.dot(values) / ones_solved.sum();
  const Eigen::VectorXd centred = values.array() - prior_mean;
  const double variance = centred.dot(correlation->solve(centred)) / static_cast<double>(values.size());
  if (!(variance > 0.0 && std::isfinite(variance)))
    throw std::invalid_argument("GaussianProcess::fit_max_likelihood: the values do not vary");
  set(std::move(correlation), values, variance, prior_mean);
}

void GaussianProcess::set(std::shared_ptr<const GpCorrelation> correlation, const Eigen::VectorXd& values,
                          double signal_variance, double prior_mean) {
  const Eigen::Index n = correlation->points().rows();
  if (values.size() != n)
    throw std::invalid_argument("GaussianProcess::fit: " + std::to_string(n) + " points but " +
                                std::to_string(values.size()) + " values");
  correlation_ = std::move(correlation);
  hyper_ = {signal_variance, correlation_->length_scale(), correlation_->noise_ratio() * signal_variance, prior_mean};
  const Eigen::VectorXd centred = values.array() - prior_mean;
  beta_ = correlation_->solve(centred);
  // K = s² R̃: log p(y) = −(y − m)ᵀR̃⁻¹(y − m) / (2 s²) − ½ log det R̃ − (n/2) log s² − (n/2) log 2π.
  const double nd = static_cast<double>(n);
  log_likelihood_ = -0.5 * centred.dot(beta_) / signal_variance - correlation_->half_log_det() -
                    0.5 * nd * std::log(signal_variance) - 0.5 * nd * std::log(2.0 * std::numbers::pi);
}

Eigen::VectorXd GaussianProcess::mean_gradient(const Eigen::VectorXd& x) const {
  // ∂r(x, x_i)/∂x = r(x, x_i) (x_i − x) / ℓ²; μ = m + rᵀβ.
  const Eigen::VectorXd r = correlation_->column(x);
  const Eigen::MatrixXd& points = correlation_->points();
  Eigen::VectorXd g = Eigen::VectorXd::Zero(x.size());
  for (Eigen::Index i = 0; i < points.rows(); ++i) g += (beta_[i] * r[i]) * (points.row(i).transpose() - x);
  return g / (hyper_.length_scale * hyper_.length_scale);
}

Eigen::VectorXd GaussianProcess::loo_standardized_residuals(const Eigen::VectorXd& inverse_diagonal) const {
  // K = s² R̃: residual_i = [K⁻¹(y − m)]_i / [K⁻¹]_ii = β_i / [R̃⁻¹]_ii, its
  // variance 1 / [K⁻¹]_ii = s² / [R̃⁻¹]_ii; their ratio β_i / √(s² [R̃⁻¹]_ii).
  return beta_.array() / (hyper_.signal_variance * inverse_diagonal.array()).sqrt();
}

double lipschitz_estimate(const GaussianProcess& gp, const std::vector<Eigen::VectorXd>& points) {
  double l = 0.0;
  for (const auto& x : points) l = std::max(l, gp.mean_gradient(x).norm());
  return l;
}

std::vector<double> gp_length_scales(const Eigen::MatrixXd& distances, double largest) {
  if (!(largest > 0.0)) throw std::invalid_argument("gp_length_scales: the largest length scale must be positive");
  if (distances.rows() != distances.cols()) throw std::invalid_argument("gp_length_scales: the distances must be square");
  double base = largest;
  const Eigen::Index count = distances.rows();
  if (count >= 2) {
    std::vector<double> d;
    d.reserve(static_cast<std::size_t>(count * (count - 1) / 2));
    for (Eigen::Index a = 0; a < count; ++a)
      for (Eigen::Index b = a + 1; b < count; ++b) d.push_back(distances(a, b));
    const auto middle = d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2);
    std::nth_element(d.begin(), middle, d.end());
    const double median = *middle;
    if (median > 0.0) base = std::min(base, median / std::sqrt(2.0 * kResolvedCorrelationGap));
  }
  return {0.5 * base, base, 2.0 * base};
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

bool lipschitz_certified(const Eigen::VectorXd& v, const std::vector<SafeBall>& balls, const Eigen::MatrixXd& margins,
                         const Eigen::VectorXd& lipschitz) {
  if (margins.rows() != static_cast<Eigen::Index>(balls.size()) || margins.cols() != lipschitz.size())
    throw std::invalid_argument("lipschitz_certified: margins must be " + std::to_string(balls.size()) + " × " +
                                std::to_string(lipschitz.size()));
  if (balls.empty() || !(lipschitz.array() > 0.0).any()) return false;
  Eigen::VectorXd d(static_cast<Eigen::Index>(balls.size()));
  for (std::size_t b = 0; b < balls.size(); ++b) d[static_cast<Eigen::Index>(b)] = (v - balls[b].center).norm();
  for (Eigen::Index j = 0; j < lipschitz.size(); ++j)
    if (lipschitz[j] > 0.0 && !lipschitz_covers(d, margins, j, lipschitz[j])) return false;
  return true;
}

bool lipschitz_covers(const Eigen::VectorXd& distances, const Eigen::MatrixXd& margins, Eigen::Index j, double l) {
  constexpr double kInside = 1.0 - 1e-12;  // as project_into_balls: round-off keeps it inside
  for (Eigen::Index b = 0; b < distances.size(); ++b)
    if (l * distances[b] <= margins(b, j) * kInside) return true;
  return false;
}

Eigen::MatrixXd pairwise_distances(const Eigen::MatrixXd& points) {
  const Eigen::Index count = points.rows();
  Eigen::MatrixXd distances(count, count);
  for (Eigen::Index a = 0; a < count; ++a)
    for (Eigen::Index c = 0; c < count; ++c) distances(a, c) = (points.row(a) - points.row(c)).norm();
  return distances;
}

LocalLipschitz local_lipschitz_constants(const std::vector<SafeBall>& balls, const Eigen::MatrixXd& margins,
                                         const Eigen::MatrixXd& points, const Eigen::MatrixXd& values,
                                         const std::vector<bool>& safe, const Eigen::MatrixXd& gradient_points,
                                         const Eigen::MatrixXd& gradient_norms, const Eigen::VectorXd& lipschitz,
                                         int k, double reach_factor, double floor) {
  return local_lipschitz_constants(balls, margins, points, pairwise_distances(points), values, safe, gradient_points,
                                   gradient_norms, lipschitz, k, reach_factor, floor);
}

LocalLipschitz local_lipschitz_constants(const std::vector<SafeBall>& balls, const Eigen::MatrixXd& margins,
                                         const Eigen::MatrixXd& points, const Eigen::MatrixXd& distances,
                                         const Eigen::MatrixXd& values, const std::vector<bool>& safe,
                                         const Eigen::MatrixXd& gradient_points, const Eigen::MatrixXd& gradient_norms,
                                         const Eigen::VectorXd& lipschitz, int k, double reach_factor, double floor) {
  const auto nb = static_cast<Eigen::Index>(balls.size());
  const Eigen::Index m = lipschitz.size(), count = points.rows();
  auto fail = [](const std::string& what) { throw std::invalid_argument("local_lipschitz_constants: " + what); };
  if (margins.rows() != nb || margins.cols() != m) fail("margins must be balls × constraints");
  if (distances.rows() != count || distances.cols() != count) fail("distances must be points × points");
  if (values.rows() != count || (count > 0 && values.cols() != m) || static_cast<Eigen::Index>(safe.size()) != count)
    fail("values and safety flags must have one row per point and one column per constraint");
  if (gradient_norms.rows() != gradient_points.rows() || (gradient_norms.rows() > 0 && gradient_norms.cols() != m))
    fail("gradient norms must have one row per gradient point and one column per constraint");
  if (k < 1 || !(reach_factor >= 1.0 && std::isfinite(reach_factor)) || !(floor > 0.0 && floor <= 1.0))
    fail("k must be >= 1, the reach factor finite and >= 1, the floor in (0, 1]");
  LocalLipschitz out;
  out.constants = Eigen::MatrixXd::Zero(nb, m);
  out.reach = Eigen::VectorXd::Zero(nb);
  if (nb == 0 || count < k) return out;
  // The observed slope of constraint j between data points a and c: a pair
  // needs a safe end (towards an unsafe point only the rise counts, its value
  // being a lower bound on the violation there).
  auto pair_slope = [&](Eigen::Index a, Eigen::Index c, Eigen::Index j) {
    const bool sa = safe[static_cast<std::size_t>(a)], sc = safe[static_cast<std::size_t>(c)];
    const double d = distances(a, c);
    if (!(sa || sc) || !(d > 0.0)) return 0.0;
    const double rise = sa && sc ? std::abs(values(c, j) - values(a, j))
                                 : std::max(0.0, sa ? values(c, j) - values(a, j) : values(a, j) - values(c, j));
    return rise / d;
  };
  std::vector<double> sorted;
  std::vector<Eigen::Index> near, near_gradients;
  for (Eigen::Index b = 0; b < nb; ++b) {
    const Eigen::VectorXd& s = balls[static_cast<std::size_t>(b)].center;
    const Eigen::VectorXd d = (points.rowwise() - s.transpose()).rowwise().norm();
    sorted.clear();
    for (Eigen::Index i = 0; i < count; ++i)
      if (d[i] > 0.0) sorted.push_back(d[i]);
    if (static_cast<int>(sorted.size()) < k) continue;
    std::nth_element(sorted.begin(), sorted.begin() + (k - 1), sorted.end());
    const double reach = reach_factor * sorted[static_cast<std::size_t>(k - 1)];
    near.clear();
    for (Eigen::Index i = 0; i < count; ++i)
      if (d[i] <= reach) near.push_back(i);
    out.reach[b] = reach;
    near_gradients.clear();
    for (Eigen::Index g = 0; g < gradient_points.rows(); ++g)
      if ((gradient_points.row(g).transpose() - s).norm() <= reach) near_gradients.push_back(g);
    for (Eigen::Index j = 0; j < m; ++j) {
      if (!(lipschitz[j] > 0.0)) continue;
      double l = floor * lipschitz[j];
      for (std::size_t a = 0; a < near.size(); ++a)
        for (std::size_t c = a + 1; c < near.size(); ++c) l = std::max(l, pair_slope(near[a], near[c], j));
      // The centre with its neighbours (the centre is safe, h_j(s) = −m_j(s)).
      const double hs = -margins(b, j);
      for (const Eigen::Index c : near) {
        if (!(d[c] > 0.0)) continue;
        const double rise = safe[static_cast<std::size_t>(c)] ? std::abs(values(c, j) - hs) : std::max(0.0, values(c, j) - hs);
        l = std::max(l, rise / d[c]);
      }
      for (const Eigen::Index g : near_gradients) l = std::max(l, gradient_norms(g, j));
      out.constants(b, j) = l;
    }
  }
  return out;
}

bool local_lipschitz_certified(const Eigen::VectorXd& v, const std::vector<SafeBall>& balls,
                               const Eigen::MatrixXd& margins, const Eigen::VectorXd& lipschitz,
                               const LocalLipschitz& local) {
  const auto nb = static_cast<Eigen::Index>(balls.size());
  if (margins.rows() != nb || margins.cols() != lipschitz.size() || local.reach.size() != nb ||
      local.constants.rows() != nb || local.constants.cols() != lipschitz.size())
    throw std::invalid_argument("local_lipschitz_certified: margins and local constants must be " +
                                std::to_string(balls.size()) + " × " + std::to_string(lipschitz.size()) +
                                ", one reach per ball");
  if (balls.empty() || !(lipschitz.array() > 0.0).any()) return false;
  constexpr double kInside = 1.0 - 1e-12;  // as project_into_balls: round-off keeps it inside
  Eigen::VectorXd d(nb);
  for (Eigen::Index b = 0; b < nb; ++b) d[b] = (v - balls[static_cast<std::size_t>(b)].center).norm();
  for (Eigen::Index j = 0; j < lipschitz.size(); ++j) {
    const double l = lipschitz[j];
    if (!(l > 0.0)) continue;
    bool covered = false;
    for (Eigen::Index b = 0; b < nb && !covered; ++b) {
      const double margin = margins(b, j) * kInside;
      covered = l * d[b] <= margin || (d[b] <= local.reach[b] * kInside && local.constants(b, j) * d[b] <= margin);
    }
    if (!covered) return false;
  }
  return true;
}

DirectionalBound fit_directional_bound(const Eigen::MatrixXd& gradients, const Eigen::MatrixXd& points,
                                       const Eigen::VectorXd& values, const std::vector<bool>& safe) {
  const Eigen::Index k = gradients.rows(), n = gradients.cols(), count = points.rows();
  if (k == 0) throw std::invalid_argument("fit_directional_bound: no gradient");
  if (count > 0 && points.cols() != n)
    throw std::invalid_argument("fit_directional_bound: the points and the gradients differ in dimension");
  if (values.size() != count || static_cast<Eigen::Index>(safe.size()) != count)
    throw std::invalid_argument("fit_directional_bound: " + std::to_string(count) + " points but " +
                                std::to_string(values.size()) + " values and " + std::to_string(safe.size()) +
                                " safety flags");
  DirectionalBound bound;
  bound.center = gradients.colwise().mean().transpose();
  const Eigen::MatrixXd spread = gradients.rowwise() - bound.center.transpose();
  Eigen::MatrixXd a = spread.transpose() * spread / static_cast<double>(k);
  const double scale = a.trace() + bound.center.squaredNorm();
  a.diagonal().array() += a.trace() / static_cast<double>(n) + 1e-12 * scale / static_cast<double>(n) + 1e-300;
  const Eigen::LLT<Eigen::MatrixXd> llt(a);
  if (llt.info() != Eigen::Success) throw std::invalid_argument("fit_directional_bound: the gradients are not finite");
  // E must contain every gradient: c >= (g − g₀)ᵀ A⁻¹ (g − g₀) = ‖L⁻¹ (g − g₀)‖².
  double c = 0.0;
  const Eigen::MatrixXd whitened = llt.matrixL().solve(spread.transpose());
  for (Eigen::Index i = 0; i < k; ++i) c = std::max(c, whitened.col(i).squaredNorm());
  // And explain every observed difference: ΔᵀAΔ from the Gram matrix U A Uᵀ.
  if (count >= 2) {
    const Eigen::MatrixXd ua = points * a;
    const Eigen::VectorXd self = (ua.cwiseProduct(points)).rowwise().sum();
    const Eigen::MatrixXd gram = ua * points.transpose();
    const Eigen::VectorXd along = points * bound.center;
    for (Eigen::Index i = 0; i < count; ++i) {
      if (!safe[static_cast<std::size_t>(i)]) continue;
      for (Eigen::Index j = 0; j < count; ++j) {
        if (j == i || (safe[static_cast<std::size_t>(j)] && j < i)) continue;
        const double r = values[j] - values[i] - (along[j] - along[i]);
        const double excess = safe[static_cast<std::size_t>(j)] ? std::abs(r) : std::max(0.0, r);
        if (!(excess > 0.0)) continue;
        const double quad = self[i] + self[j] - 2.0 * gram(i, j);
        if (!(quad > 0.0)) continue;  // the same point twice
        c = std::max(c, excess * excess / quad);
      }
    }
  }
  bound.root = std::sqrt(c) * Eigen::MatrixXd(llt.matrixU());
  return bound;
}

DirectionalCertificate::DirectionalCertificate(const std::vector<SafeBall>& balls, const Eigen::MatrixXd& margins,
                                               const Eigen::VectorXd& lipschitz,
                                               const std::vector<DirectionalBound>& bounds)
    : balls_(balls), margins_(margins), lipschitz_(lipschitz), bounds_(bounds) {
  if (margins.rows() != static_cast<Eigen::Index>(balls.size()) || margins.cols() != lipschitz.size())
    throw std::invalid_argument("DirectionalCertificate: margins must be " + std::to_string(balls.size()) + " × " +
                                std::to_string(lipschitz.size()));
  if (!bounds.empty() && static_cast<Eigen::Index>(bounds.size()) != lipschitz.size())
    throw std::invalid_argument("DirectionalCertificate: " + std::to_string(lipschitz.size()) +
                                " constraints but " + std::to_string(bounds.size()) + " directional bounds");
  bounds_.resize(static_cast<std::size_t>(lipschitz.size()));
  root_centers_.resize(bounds_.size());
  center_dots_.resize(bounds_.size());
  if (balls.empty()) return;
  Eigen::MatrixXd centers(balls.front().center.size(), static_cast<Eigen::Index>(balls.size()));
  for (std::size_t b = 0; b < balls.size(); ++b) centers.col(static_cast<Eigen::Index>(b)) = balls[b].center;
  for (std::size_t j = 0; j < bounds_.size(); ++j) {
    if (bounds_[j].empty()) continue;
    if (bounds_[j].root.cols() != centers.rows() || bounds_[j].center.size() != centers.rows())
      throw std::invalid_argument("DirectionalCertificate: a directional bound differs from the balls in dimension");
    root_centers_[j] = bounds_[j].root * centers;
    center_dots_[j] = centers.transpose() * bounds_[j].center;
  }
}

bool DirectionalCertificate::certified(const Eigen::VectorXd& v) const {
  if (balls_.empty() || !(lipschitz_.array() > 0.0).any()) return false;
  constexpr double kInside = 1.0 - 1e-12;  // as project_into_balls: round-off keeps it inside
  const auto count = static_cast<Eigen::Index>(balls_.size());
  Eigen::VectorXd d(count);
  for (Eigen::Index b = 0; b < count; ++b) d[b] = (v - balls_[static_cast<std::size_t>(b)].center).norm();
  Eigen::VectorXd rv;
  for (Eigen::Index j = 0; j < lipschitz_.size(); ++j) {
    const double l = lipschitz_[j];
    if (!(l > 0.0)) continue;
    const DirectionalBound& bound = bounds_[static_cast<std::size_t>(j)];
    const bool directional = !bound.empty();
    double gv = 0.0;
    if (directional) {
      rv = bound.root * v;
      gv = bound.center.dot(v);
    }
    bool covered = false;
    for (Eigen::Index b = 0; b < count && !covered; ++b) {
      double rise = l * d[b];
      if (directional && rise > margins_(b, j) * kInside)
        rise = std::min(rise, gv - center_dots_[static_cast<std::size_t>(j)][b] +
                                  (rv - root_centers_[static_cast<std::size_t>(j)].col(b)).norm());
      covered = rise <= margins_(b, j) * kInside;
    }
    if (!covered) return false;
  }
  return true;
}

}  // namespace safeprio::optimize
