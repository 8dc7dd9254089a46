// The safe-exploration methods (safe-cmaes, safe-trust) and their pieces:
// GP posterior against a hand-computed case, the Lipschitz estimate on
// functions of known gradient norm, the projection into the safe balls, the
// per-constraint Lipschitz certificate, safe-trust's step-size rule, no
// unsafe evaluation on a linear safety function, checkpoint/resume bitwise.
#include "safeprio/optimize/optimizer.hpp"
#include "safeprio/optimize/safe_exploration.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <random>

namespace safeprio::optimize {
namespace {

// ---- GP: 1-D points 0, 1, 2 with values 1, 3, 2; s² = 1, ℓ = 1, no noise.
// K = [[1, a, b], [a, 1, a], [b, a, 1]] with a = e^{-1/2}, b = e^{-2}; its
// inverse by cofactors, written out (not through a library solve).
struct Hand3 {
  double a = std::exp(-0.5), b = std::exp(-2.0);
  double inv[3][3];
  Hand3() {
    const double det = 1.0 * (1.0 - a * a) - a * (a - a * b) + b * (a * a - b);
    const double cof[3][3] = {{1.0 - a * a, -(a - a * b), a * a - b},
                              {-(a - b * a), 1.0 - b * b, -(a - a * b)},
                              {a * a - b, -(a - b * a), 1.0 - a * a}};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) inv[i][j] = cof[j][i] / det;
  }
  double k(double x, double xi) const { return std::exp(-0.5 * (x - xi) * (x - xi)); }
  double mean(double x, double prior) const {
    const double y[3] = {1.0 - prior, 3.0 - prior, 2.0 - prior}, xs[3] = {0, 1, 2};
    double m = prior;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) m += k(x, xs[i]) * inv[i][j] * y[j];
    return m;
  }
  double variance(double x) const {
    const double xs[3] = {0, 1, 2};
    double q = 0.0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) q += k(x, xs[i]) * inv[i][j] * k(x, xs[j]);
    return 1.0 - q;
  }
};

GaussianProcess fit3(double prior) {
  Eigen::MatrixXd x(3, 1);
  x << 0, 1, 2;
  Eigen::VectorXd y(3);
  y << 1, 3, 2;
  GaussianProcess gp;
  gp.fit(x, y, {1.0, 1.0, 0.0, prior});
  return gp;
}

TEST(SafeExploration, GpPosteriorMatchesAHandComputedThreePointCase) {
  const Hand3 hand;
  for (const double prior : {0.0, 2.0}) {
    const GaussianProcess gp = fit3(prior);
    for (const double x : {-0.7, 0.0, 0.5, 1.0, 1.6, 3.0}) {
      Eigen::VectorXd p(1);
      p << x;
      EXPECT_NEAR(gp.mean(p), hand.mean(x, prior), 1e-12) << x;
      EXPECT_NEAR(gp.variance(p), hand.variance(x), 1e-12) << x;
    }
  }
  // Interpolation without noise: the data back, with zero variance.
  const GaussianProcess gp = fit3(0.0);
  Eigen::VectorXd p(1);
  p << 1.0;
  EXPECT_NEAR(gp.mean(p), 3.0, 1e-12);
  EXPECT_NEAR(gp.variance(p), 0.0, 1e-12);
}

// Maximum likelihood on the same three points: m̂ = 1ᵀK⁻¹y / 1ᵀK⁻¹1 and
// ŝ² = (y − m̂)ᵀK⁻¹(y − m̂) / 3 with the hand inverse of the correlation
// matrix, the profile log likelihood, and no other variance does better.
TEST(SafeExploration, GpMaximumLikelihoodMatchesTheHandComputedClosedForms) {
  const Hand3 hand;
  const double y[3] = {1, 3, 2};
  double one_inv_one = 0.0, one_inv_y = 0.0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      one_inv_one += hand.inv[i][j];
      one_inv_y += hand.inv[i][j] * y[j];
    }
  const double m = one_inv_y / one_inv_one;
  double q = 0.0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) q += (y[i] - m) * hand.inv[i][j] * (y[j] - m);
  const double s2 = q / 3.0;
  const double det = 1.0 * (1.0 - hand.a * hand.a) - hand.a * (hand.a - hand.a * hand.b) +
                     hand.b * (hand.a * hand.a - hand.b);
  const double ll = -1.5 - 0.5 * std::log(det) - 1.5 * std::log(s2) - 1.5 * std::log(2.0 * std::numbers::pi);

  Eigen::MatrixXd x(3, 1);
  x << 0, 1, 2;
  const Eigen::Vector3d values(1, 3, 2);
  auto correlation = std::make_shared<const GpCorrelation>(x, 1.0, 0.0);
  GaussianProcess gp;
  gp.fit_max_likelihood(correlation, values);
  EXPECT_NEAR(gp.hyperparameters().prior_mean, m, 1e-12);
  EXPECT_NEAR(gp.hyperparameters().signal_variance, s2, 1e-12);
  EXPECT_NEAR(gp.log_marginal_likelihood(), ll, 1e-12);
  for (const double xi : {-0.7, 0.5, 1.6, 3.0}) {
    Eigen::VectorXd p(1);
    p << xi;
    EXPECT_NEAR(gp.mean(p), hand.mean(xi, m), 1e-12) << xi;
    EXPECT_NEAR(gp.variance(p), s2 * hand.variance(xi), 1e-12) << xi;
  }
  for (const double factor : {0.5, 0.9, 1.1, 2.0}) {
    GaussianProcess other;
    other.fit(x, values, {factor * s2, 1.0, 0.0, m});
    EXPECT_LT(other.log_marginal_likelihood(), gp.log_marginal_likelihood()) << factor;
    other.fit(x, values, {s2, 1.0, 0.0, m + factor - 1.0});
    EXPECT_LT(other.log_marginal_likelihood(), gp.log_marginal_likelihood()) << factor;
  }
  EXPECT_THROW(gp.fit_max_likelihood(correlation, Eigen::Vector3d(2, 2, 2)), std::invalid_argument);
  EXPECT_THROW(gp.fit_max_likelihood(correlation, Eigen::Vector2d(2, 1)), std::invalid_argument);
}

// The closed-form leave-one-out residuals against refitting without the point.
TEST(SafeExploration, GpLeaveOneOutResidualsMatchRefitsWithoutThePoint) {
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  const int count = 7;
  Eigen::MatrixXd x(count, 2);
  Eigen::VectorXd y(count);
  for (int i = 0; i < count; ++i) {
    x(i, 0) = normal(rng);
    x(i, 1) = normal(rng);
    y[i] = std::sin(2.0 * x(i, 0)) + x(i, 1);
  }
  auto correlation = std::make_shared<const GpCorrelation>(x, 0.8, 1e-3);
  GaussianProcess gp;
  gp.fit_max_likelihood(correlation, y);
  const Eigen::VectorXd z = gp.loo_standardized_residuals(correlation->inverse_diagonal());
  const GpHyperparameters h = gp.hyperparameters();
  for (int i = 0; i < count; ++i) {
    Eigen::MatrixXd xo(count - 1, 2);
    Eigen::VectorXd yo(count - 1);
    for (int k = 0, r = 0; k < count; ++k)
      if (k != i) {
        xo.row(r) = x.row(k);
        yo[r++] = y[k];
      }
    GaussianProcess without;
    without.fit(xo, yo, h);
    const Eigen::VectorXd at = x.row(i).transpose();
    const double expected = (y[i] - without.mean(at)) / std::sqrt(without.variance(at) + h.noise_variance);
    EXPECT_NEAR(z[i], expected, 1e-8 * (1.0 + std::abs(expected))) << i;
  }
}

TEST(SafeExploration, GpMeanGradientMatchesFiniteDifferences) {
  std::mt19937 rng(3);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd x(12, 3);
  Eigen::VectorXd y(12);
  for (int i = 0; i < 12; ++i) {
    for (int j = 0; j < 3; ++j) x(i, j) = normal(rng);
    y[i] = std::sin(x(i, 0)) + x(i, 1) * x(i, 2);
  }
  GaussianProcess gp;
  gp.fit(x, y, {2.0, 1.3, 1e-6, 0.5});
  const Eigen::Vector3d at(0.2, -0.4, 0.7);
  const Eigen::VectorXd g = gp.mean_gradient(at);
  for (int j = 0; j < 3; ++j) {
    const double h = 1e-6;
    Eigen::Vector3d up = at, down = at;
    up[j] += h;
    down[j] -= h;
    EXPECT_NEAR(g[j], (gp.mean(up) - gp.mean(down)) / (2 * h), 1e-6);
  }
}

TEST(SafeExploration, GpFitRejectsBadInput) {
  GaussianProcess gp;
  EXPECT_THROW(gp.fit(Eigen::MatrixXd(0, 2), Eigen::VectorXd(0), {}), std::invalid_argument);
  EXPECT_THROW(gp.fit(Eigen::MatrixXd::Zero(2, 2), Eigen::VectorXd::Zero(3), {}), std::invalid_argument);
  EXPECT_THROW(gp.fit(Eigen::MatrixXd::Zero(1, 2), Eigen::VectorXd::Zero(1), {1.0, -1.0, 0.0, 0.0}),
               std::invalid_argument);
}

// Dense data on a 2-D grid of [-1, 1]², GP with a length scale of the grid's size.
GaussianProcess fit_grid(double (*f)(double, double), std::vector<Eigen::VectorXd>& points) {
  const int side = 9;
  Eigen::MatrixXd x(side * side, 2);
  Eigen::VectorXd y(side * side);
  points.clear();
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j) {
      const int r = i * side + j;
      x(r, 0) = -1.0 + 2.0 * i / (side - 1);
      x(r, 1) = -1.0 + 2.0 * j / (side - 1);
      y[r] = f(x(r, 0), x(r, 1));
      points.push_back(x.row(r).transpose());
    }
  const double mean = y.mean();
  GaussianProcess gp;
  gp.fit(x, y, {(y.array() - mean).square().mean() + 1.0, 1.0, 1e-10, mean});
  return gp;
}

TEST(SafeExploration, LipschitzEstimateOfALinearFunctionIsItsGradientNorm) {
  std::vector<Eigen::VectorXd> points;
  const GaussianProcess gp = fit_grid([](double a, double b) { return 3.0 * a - 4.0 * b + 1.0; }, points);
  // Inside the data the GP mean is the plane; its gradient norm is 5.
  std::vector<Eigen::VectorXd> inner;
  for (const auto& p : points)
    if (p.cwiseAbs().maxCoeff() <= 0.5) inner.push_back(p);
  EXPECT_NEAR(lipschitz_estimate(gp, inner), 5.0, 0.05 * 5.0);
  EXPECT_NEAR(lipschitz_estimate(gp, points), 5.0, 0.05 * 5.0);
  EXPECT_EQ(lipschitz_estimate(gp, {}), 0.0);
}

TEST(SafeExploration, LipschitzEstimateOfAQuadraticIsItsLargestGradientNorm) {
  std::vector<Eigen::VectorXd> points;
  const GaussianProcess gp = fit_grid([](double a, double b) { return a * a + 2.0 * b * b; }, points);
  // ∇ = (2a, 4b): on [-1/2, 1/2]² the largest norm is ‖(1, 2)‖ = √5.
  std::vector<Eigen::VectorXd> inner;
  for (const auto& p : points)
    if (p.cwiseAbs().maxCoeff() <= 0.5 + 1e-12) inner.push_back(p);
  EXPECT_NEAR(lipschitz_estimate(gp, inner), std::sqrt(5.0), 0.05 * std::sqrt(5.0));
  // At the origin alone the gradient vanishes.
  EXPECT_NEAR(lipschitz_estimate(gp, {Eigen::Vector2d::Zero()}), 0.0, 0.05);
}

TEST(SafeExploration, GpLengthScalesFollowTheDataByHand) {
  // Three points on a line at 0, 1 and 3: pairwise distances 1, 3 and 2, median 2.
  Eigen::MatrixXd points(3, 1);
  points << 0.0, 1.0, 3.0;
  const Eigen::MatrixXd d = pairwise_distances(points);
  const double l0 = 2.0 / std::sqrt(2.0 * 1e-4);  // 141.42...: d_med²/(2ℓ₀²) = 10⁻⁴
  const std::vector<double> close = gp_length_scales(d, 1000.0);
  ASSERT_EQ(close.size(), 3u);
  EXPECT_NEAR(close[0], 0.5 * l0, 1e-12 * l0);
  EXPECT_NEAR(close[1], l0, 1e-12 * l0);
  EXPECT_NEAR(close[2], 2.0 * l0, 1e-12 * l0);
  // Data the unit-step grid resolves: that grid.
  EXPECT_EQ(gp_length_scales(d, 10.0), (std::vector<double>{5.0, 10.0, 20.0}));
  // One point, or points that coincide, say nothing of a spread.
  EXPECT_EQ(gp_length_scales(pairwise_distances(Eigen::MatrixXd::Zero(1, 2)), 4.0), (std::vector<double>{2.0, 4.0, 8.0}));
  EXPECT_EQ(gp_length_scales(pairwise_distances(Eigen::MatrixXd::Zero(4, 2)), 4.0), (std::vector<double>{2.0, 4.0, 8.0}));
  EXPECT_THROW(gp_length_scales(d, 0.0), std::invalid_argument);
  EXPECT_THROW(gp_length_scales(Eigen::MatrixXd::Zero(2, 3), 1.0), std::invalid_argument);
}

// Late in a run the data sit in a cloud far smaller than the start's unit
// step. A GP with the unit-step length scales (½, 1, 2 × √n) sees every
// correlation as 1 to within 10⁻⁹, below its noise ratio of 10⁻⁸: its mean
// is flattened, and the Lipschitz estimate from its gradient falls below the
// gradient norm (here 3.7 for 5), so the balls reach past the boundary. With
// the length scales of the data (gp_length_scales) the estimate is the
// gradient norm again.
TEST(SafeExploration, LipschitzEstimateOfALinearFunctionOnATinyCloud) {
  const int n = 15, count = 150;
  std::mt19937 rng(3);
  std::normal_distribution<double> normal;
  Eigen::VectorXd g(n);
  for (int i = 0; i < n; ++i) g[i] = normal(rng);
  g *= 5.0 / g.norm();
  Eigen::MatrixXd u(count, n);
  Eigen::VectorXd y(count);
  std::vector<Eigen::VectorXd> at;
  for (int k = 0; k < count; ++k) {
    Eigen::VectorXd z(n);
    for (int i = 0; i < n; ++i) z[i] = normal(rng);
    u.row(k) = (1e-4 * z / std::sqrt(static_cast<double>(n))).transpose();
    y[k] = -0.01 + g.dot(u.row(k).transpose());
    at.push_back(u.row(k).transpose());
  }
  auto estimate = [&](const std::vector<double>& scales) {
    GaussianProcess best, candidate;
    double best_ll = -std::numeric_limits<double>::infinity();
    for (const double l : scales) {
      candidate.fit_max_likelihood(std::make_shared<const GpCorrelation>(u, l, 1e-8), y);
      if (candidate.log_marginal_likelihood() > best_ll) {
        best_ll = candidate.log_marginal_likelihood();
        best = candidate;
      }
    }
    return lipschitz_estimate(best, at);
  };
  const double root_n = std::sqrt(static_cast<double>(n));
  EXPECT_NEAR(estimate(gp_length_scales(pairwise_distances(u), root_n)), 5.0, 0.05 * 5.0);
  EXPECT_LT(estimate({0.5 * root_n, root_n, 2.0 * root_n}), 0.9 * 5.0);
}

TEST(SafeExploration, ProjectionNeverLeavesTheSafeBalls) {
  std::mt19937 rng(11);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> radius(0.0, 1.5);
  for (int trial = 0; trial < 500; ++trial) {
    const int n = 1 + trial % 6;
    std::vector<SafeBall> balls(static_cast<std::size_t>(1 + trial % 5));
    for (auto& b : balls) {
      b.center = Eigen::VectorXd(n);
      for (int i = 0; i < n; ++i) b.center[i] = 2.0 * normal(rng);
      b.radius = trial % 7 == 0 ? 0.0 : radius(rng);
    }
    Eigen::VectorXd x(n);
    for (int i = 0; i < n; ++i) x[i] = 3.0 * normal(rng);
    int index = -1;
    const Eigen::VectorXd p = project_into_balls(x, balls, &index);
    ASSERT_GE(index, 0);
    const SafeBall& in = balls[static_cast<std::size_t>(index)];
    EXPECT_LE((p - in.center).norm(), in.radius) << trial;
    // The nearest point of the union: no ball has a closer point.
    for (const auto& b : balls) {
      const double d = std::max(0.0, (x - b.center).norm() - b.radius);
      EXPECT_LE((p - x).norm(), d + 1e-9) << trial;
    }
    // A point inside a ball stays where it is.
    const Eigen::VectorXd inside = in.center + 0.5 * (p - in.center);
    EXPECT_EQ(project_into_balls(inside, balls), inside);
  }
  EXPECT_THROW(project_into_balls(Eigen::VectorXd::Zero(2), {}), std::invalid_argument);
}

// The per-constraint Lipschitz certificate, by hand in 1-D: safe points 0
// and 1, margins (1, 0.1) and (0.1, 1) of two constraints, both 1-Lipschitz.
// The balls of radius min_j margin_j / L_j are [-0.1, 0.1] and [0.9, 1.1];
// the certificate also holds 0.5 (constraint 1 from 0: 0.5 <= 1, constraint
// 2 from 1: 0.5 <= 1) but not -0.5 (constraint 2: 0.5 > 0.1 from 0, 1.5 > 1
// from 1) nor 1.95 (constraint 1: 1.95 > 1 from 0, 0.95 > 0.1 from 1).
TEST(SafeExploration, LipschitzCertificateByHandInOneDimension) {
  std::vector<SafeBall> balls = {{Eigen::VectorXd::Constant(1, 0.0), 0.1}, {Eigen::VectorXd::Constant(1, 1.0), 0.1}};
  Eigen::MatrixXd margins(2, 2);
  margins << 1.0, 0.1, 0.1, 1.0;
  const Eigen::Vector2d lipschitz(1.0, 1.0);
  auto at = [&](double v) { return lipschitz_certified(Eigen::VectorXd::Constant(1, v), balls, margins, lipschitz); };
  EXPECT_TRUE(at(0.05));   // inside a ball
  EXPECT_TRUE(at(0.5));    // in no ball, certified constraint by constraint
  EXPECT_TRUE(at(0.9));
  EXPECT_FALSE(at(-0.5));
  EXPECT_FALSE(at(1.95));
  EXPECT_FALSE(at(-0.2));  // constraint 2: 0.2 > 0.1 from 0, 1.2 > 1 from 1
  // A constraint without a slope (L = 0) is not read; none with one: nothing is known.
  EXPECT_TRUE(lipschitz_certified(Eigen::VectorXd::Constant(1, -0.5), balls, margins, Eigen::Vector2d(1.0, 0.0)));
  EXPECT_FALSE(lipschitz_certified(Eigen::VectorXd::Constant(1, 0.0), balls, margins, Eigen::Vector2d::Zero()));
  EXPECT_THROW(lipschitz_certified(Eigen::VectorXd::Zero(1), balls, Eigen::MatrixXd::Zero(3, 2), lipschitz),
               std::invalid_argument);
}

// Against the functions themselves: h_j(x) = a_jᵀx + c_j with ‖a_j‖ = L_j
// (exactly L_j-Lipschitz), safe at every centre. Every certified point is
// safe for every h_j, every point of a ball of radius min_j margin_j / L_j
// is certified, and a point some h_j violates never is.
TEST(SafeExploration, LipschitzCertificateIsSoundOnLinearFunctionsAndHoldsTheBalls) {
  std::mt19937 rng(17);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  int certified_outside_balls = 0, certified = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int n = 1 + trial % 5, m = 1 + trial % 3, count = 1 + trial % 6;
    std::vector<Eigen::VectorXd> a(static_cast<std::size_t>(m));
    Eigen::VectorXd lipschitz(m), c(m);
    std::vector<SafeBall> balls(static_cast<std::size_t>(count));
    for (auto& b : balls) {
      b.center = Eigen::VectorXd(n);
      for (int i = 0; i < n; ++i) b.center[i] = normal(rng);
    }
    for (int j = 0; j < m; ++j) {
      a[static_cast<std::size_t>(j)] = Eigen::VectorXd(n);
      for (int i = 0; i < n; ++i) a[static_cast<std::size_t>(j)][i] = normal(rng);
      lipschitz[j] = a[static_cast<std::size_t>(j)].norm();
      double worst = -1e300;  // c_j: the largest h_j over the centres is −margin
      for (const auto& b : balls) worst = std::max(worst, a[static_cast<std::size_t>(j)].dot(b.center));
      c[j] = -worst - 0.5 * uniform(rng);
    }
    Eigen::MatrixXd margins(count, m);
    for (int b = 0; b < count; ++b)
      for (int j = 0; j < m; ++j)
        margins(b, j) = -(a[static_cast<std::size_t>(j)].dot(balls[static_cast<std::size_t>(b)].center) + c[j]);
    for (int b = 0; b < count; ++b) {
      double r = 1e300;
      for (int j = 0; j < m; ++j) r = std::min(r, margins(b, j) / lipschitz[j]);
      balls[static_cast<std::size_t>(b)].radius = r;
    }
    for (int probe = 0; probe < 20; ++probe) {
      const SafeBall& near = balls[static_cast<std::size_t>(probe % count)];
      Eigen::VectorXd dir(n);
      for (int i = 0; i < n; ++i) dir[i] = normal(rng);
      dir.normalize();
      const double reach = (probe % 2 == 0 ? 0.999 * uniform(rng) : 4.0 * uniform(rng)) * near.radius;
      const Eigen::VectorXd v = near.center + reach * dir;
      bool safe = true;
      for (int j = 0; j < m; ++j) safe = safe && a[static_cast<std::size_t>(j)].dot(v) + c[j] <= 0.0;
      const bool yes = lipschitz_certified(v, balls, margins, lipschitz);
      if (yes) {
        EXPECT_TRUE(safe) << trial << " " << probe;
      }
      if (!safe) {
        EXPECT_FALSE(yes) << trial << " " << probe;
      }
      if (probe % 2 == 0) {
        EXPECT_TRUE(yes) << trial << " " << probe;  // inside a ball
      }
      certified += yes ? 1 : 0;
      bool in_ball = false;
      for (const auto& b : balls) in_ball = in_ball || (v - b.center).norm() <= b.radius;
      certified_outside_balls += yes && !in_ball ? 1 : 0;
    }
  }
  // The certificate is larger than the balls (not a test that cannot fail
  // the other way: points outside every ball are certified).
  EXPECT_GT(certified_outside_balls, 0) << "of " << certified;
}

// Local constants by hand, 1-D, one constraint: safe data at u = 0, 1, 2
// (h = −1, −0.9, −0.8: slope 0.1) and an unsafe one at u = 10 (h = 3; the
// rise towards it from 2 is 3.8 / 8 = 0.475, the global L). GP gradient
// norms 0.12 at u = 0.5 and 0.9 at u = 6.5. Balls at 0 and 2; k = 2, reach
// factor 2, floor 0.1. Ball 0: nearest data at 1, 2 (then 10): d₂ = 2, R = 4,
// neighbourhood {0, 1, 2} (10 is outside), slopes 0.1, gradient 0.12 at 0.5
// (6.5 outside), floor 0.0475: L(0) = 0.12. Ball 2: data at 1, 2 (u = 1, 0),
// R = 4, the same neighbourhood, 6.5 lies 4.5 away: L(2) = 0.12. With k = 4
// (only 3 other points) neither ball has a local constant.
TEST(SafeExploration, LocalLipschitzConstantsByHandInOneDimension) {
  Eigen::MatrixXd points(4, 1), values(4, 1), gradient_points(2, 1), gradient_norms(2, 1);
  points << 0, 1, 2, 10;
  values << -1.0, -0.9, -0.8, 3.0;
  gradient_points << 0.5, 6.5;
  gradient_norms << 0.12, 0.9;
  const std::vector<bool> safe = {true, true, true, false};
  const std::vector<SafeBall> balls = {{Eigen::VectorXd::Constant(1, 0.0), 0.0}, {Eigen::VectorXd::Constant(1, 2.0), 0.0}};
  Eigen::MatrixXd margins(2, 1);
  margins << 1.0, 0.8;
  const Eigen::VectorXd global = Eigen::VectorXd::Constant(1, 0.475);
  const LocalLipschitz local =
      local_lipschitz_constants(balls, margins, points, values, safe, gradient_points, gradient_norms, global, 2, 2.0, 0.1);
  EXPECT_DOUBLE_EQ(local.reach[0], 4.0);
  EXPECT_DOUBLE_EQ(local.reach[1], 4.0);
  EXPECT_NEAR(local.constants(0, 0), 0.12, 1e-15);
  EXPECT_NEAR(local.constants(1, 0), 0.12, 1e-15);
  // Without the gradient points: the slopes 0.1; with a floor of ½: 0.2375.
  const LocalLipschitz slopes = local_lipschitz_constants(balls, margins, points, values, safe, Eigen::MatrixXd(0, 1),
                                                          Eigen::MatrixXd(0, 1), global, 2, 2.0, 0.1);
  EXPECT_NEAR(slopes.constants(0, 0), 0.1, 1e-12);
  const LocalLipschitz floored = local_lipschitz_constants(balls, margins, points, values, safe, Eigen::MatrixXd(0, 1),
                                                           Eigen::MatrixXd(0, 1), global, 2, 2.0, 0.5);
  EXPECT_NEAR(floored.constants(0, 0), 0.2375, 1e-15);
  // Reach factor 5: R = 10 takes in the unsafe point: the rise 0.475 from u = 2.
  const LocalLipschitz wide = local_lipschitz_constants(balls, margins, points, values, safe, Eigen::MatrixXd(0, 1),
                                                        Eigen::MatrixXd(0, 1), global, 2, 5.0, 0.1);
  EXPECT_NEAR(wide.constants(0, 0), 0.475, 1e-15);
  const LocalLipschitz few =
      local_lipschitz_constants(balls, margins, points, values, safe, gradient_points, gradient_norms, global, 4, 2.0, 0.1);
  EXPECT_EQ(few.reach[0], 0.0);
  EXPECT_EQ(few.reach[1], 0.0);
  // The data's order does not matter: the unsafe point first gives the same
  // rise towards it, and the given pairwise distances the same constants.
  Eigen::MatrixXd permuted_points(4, 1), permuted_values(4, 1), distances(4, 4);
  permuted_points << 10, 2, 0, 1;
  permuted_values << 3.0, -0.8, -1.0, -0.9;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) distances(i, j) = std::abs(permuted_points(i, 0) - permuted_points(j, 0));
  EXPECT_EQ(pairwise_distances(permuted_points), distances);
  const std::vector<bool> permuted_safe = {false, true, true, true};
  const LocalLipschitz permuted = local_lipschitz_constants(balls, margins, permuted_points, distances, permuted_values,
                                                            permuted_safe, Eigen::MatrixXd(0, 1), Eigen::MatrixXd(0, 1),
                                                            global, 2, 5.0, 0.1);
  EXPECT_NEAR(permuted.constants(0, 0), 0.475, 1e-15);
  EXPECT_EQ(permuted.constants, local_lipschitz_constants(balls, margins, permuted_points, permuted_values, permuted_safe,
                                                          Eigen::MatrixXd(0, 1), Eigen::MatrixXd(0, 1), global, 2, 5.0,
                                                          0.1)
                                    .constants);
  EXPECT_THROW(local_lipschitz_constants(balls, margins, permuted_points, Eigen::MatrixXd::Zero(3, 3), permuted_values,
                                         permuted_safe, Eigen::MatrixXd(0, 1), Eigen::MatrixXd(0, 1), global, 2, 5.0, 0.1),
               std::invalid_argument);
  // The certificate: from 0 the global ball reaches 1 / 0.475 = 2.105, the
  // local one 1 / 0.12 = 8.33 but only within R = 4; from 2 to 2 + 4.
  auto at = [&](double v, const LocalLipschitz& l) {
    return local_lipschitz_certified(Eigen::VectorXd::Constant(1, v), balls, margins, global, l);
  };
  EXPECT_TRUE(at(-2.0, local));  // the global ball
  EXPECT_TRUE(at(-3.9, local));  // local only: 0.468 <= 1, within R
  EXPECT_FALSE(at(-3.9, few));   // no local constant: the global L alone
  EXPECT_FALSE(at(-4.1, local));  // beyond the reach
  EXPECT_TRUE(at(5.9, local));    // from 2: 0.12 · 3.9 <= 0.8
  EXPECT_FALSE(at(6.1, local));
  EXPECT_THROW(local_lipschitz_constants(balls, margins, points, values, safe, gradient_points, gradient_norms, global,
                                         0, 2.0, 0.1),
               std::invalid_argument);
  EXPECT_THROW(local_lipschitz_constants(balls, margins, points, values, safe, gradient_points, gradient_norms, global,
                                         2, 0.5, 0.1),
               std::invalid_argument);
  EXPECT_THROW(local_lipschitz_constants(balls, margins, points, values, safe, gradient_points, gradient_norms, global,
                                         2, 2.0, 0.0),
               std::invalid_argument);
  EXPECT_THROW(local_lipschitz_certified(Eigen::VectorXd::Zero(1), balls, margins, global, LocalLipschitz{}),
               std::invalid_argument);
}

// h(u) = −1 + a u₁ + b max(0, u₁ − c): flat (slope a) for u₁ <= c, steep
// (a + b) beyond, so its Lipschitz constant on a ball B(s, R) is a when
// s₁ + R <= c, else a + b (the global one). With these true local constants
// no point the certificate accepts is unsafe, and points beyond the global
// balls are accepted. The estimate from dense data: never above the true
// constant of its ball (only pairs inside the ball are read, and a pair's
// slope inside a convex set is at most the set's constant) and never below
// floor · global.
TEST(SafeExploration, LocalLipschitzCertificateIsSoundOnAPiecewiseLinearFunction) {
  const double a = 0.5, b = 4.5, c = 1.0;
  auto h = [&](const Eigen::VectorXd& u) { return -1.0 + a * u[0] + b * std::max(0.0, u[0] - c); };
  std::mt19937 rng(29);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  int beyond_global = 0, accepted = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 1 + trial % 4, count = 1 + trial % 5;
    std::vector<SafeBall> balls(static_cast<std::size_t>(count));
    Eigen::MatrixXd margins(count, 1);
    LocalLipschitz local{Eigen::MatrixXd(count, 1), Eigen::VectorXd(count)};
    for (int k = 0; k < count; ++k) {
      Eigen::VectorXd s(n);
      for (int i = 0; i < n; ++i) s[i] = normal(rng);
      s[0] = std::min(s[0], 1.5) - 0.5 * uniform(rng);  // h(s) < 0 needs s₁ < 1.2
      if (h(s) >= 0.0) s[0] = -1.0;
      balls[static_cast<std::size_t>(k)] = {s, 0.0};
      margins(k, 0) = -h(s);
      local.reach[k] = 3.0 * uniform(rng);
      local.constants(k, 0) = s[0] + local.reach[k] <= c ? a : a + b;
    }
    const Eigen::VectorXd global = Eigen::VectorXd::Constant(1, a + b);
    for (int probe = 0; probe < 30; ++probe) {
      const SafeBall& near = balls[static_cast<std::size_t>(probe % count)];
      Eigen::VectorXd dir(n);
      for (int i = 0; i < n; ++i) dir[i] = normal(rng);
      const Eigen::VectorXd v = near.center + 4.0 * uniform(rng) * dir.normalized();
      const bool yes = local_lipschitz_certified(v, balls, margins, global, local);
      if (yes) {
        EXPECT_LE(h(v), 0.0) << trial << " " << probe;
      }
      bool in_global = false;
      for (int k = 0; k < count; ++k)
        in_global = in_global || (a + b) * (v - balls[static_cast<std::size_t>(k)].center).norm() <= margins(k, 0);
      accepted += yes ? 1 : 0;
      beyond_global += yes && !in_global ? 1 : 0;
    }
  }
  EXPECT_GT(beyond_global, 100) << "of " << accepted;

  // The estimate: a 2-D grid of spacing 0.25 on [−2, 2]², every grid point a ball.
  std::vector<Eigen::VectorXd> grid;
  for (int i = 0; i <= 16; ++i)
    for (int j = 0; j <= 16; ++j) grid.push_back(Eigen::Vector2d(-2.0 + 0.25 * i, -2.0 + 0.25 * j));
  const auto count = static_cast<Eigen::Index>(grid.size());
  Eigen::MatrixXd points(count, 2), values(count, 1);
  std::vector<bool> safe(static_cast<std::size_t>(count));
  std::vector<SafeBall> balls;
  std::vector<Eigen::Index> ball_point;
  for (Eigen::Index i = 0; i < count; ++i) {
    points.row(i) = grid[static_cast<std::size_t>(i)].transpose();
    values(i, 0) = h(grid[static_cast<std::size_t>(i)]);
    safe[static_cast<std::size_t>(i)] = values(i, 0) <= 0.0;
    if (safe[static_cast<std::size_t>(i)]) {
      balls.push_back({grid[static_cast<std::size_t>(i)], 0.0});
      ball_point.push_back(i);
    }
  }
  Eigen::MatrixXd margins(static_cast<Eigen::Index>(balls.size()), 1);
  for (std::size_t k = 0; k < balls.size(); ++k) margins(static_cast<Eigen::Index>(k), 0) = -values(ball_point[k], 0);
  const Eigen::VectorXd global = Eigen::VectorXd::Constant(1, a + b);
  const LocalLipschitz estimate = local_lipschitz_constants(balls, margins, points, values, safe, Eigen::MatrixXd(0, 2),
                                                            Eigen::MatrixXd(0, 1), global, 3, 2.0, 0.05);
  int flat = 0, steep = 0, steep_seen = 0;
  for (std::size_t k = 0; k < balls.size(); ++k) {
    const auto kk = static_cast<Eigen::Index>(k);
    // 2 × the distance to the 3rd nearest grid point: 0.25, at a corner √(2 · 0.25²).
    const bool corner = std::abs(balls[k].center[0]) == 2.0 && std::abs(balls[k].center[1]) == 2.0;
    ASSERT_NEAR(estimate.reach[kk], corner ? 2.0 * std::sqrt(0.125) : 0.5, 1e-12) << k;
    const bool flat_ball = balls[k].center[0] + estimate.reach[kk] <= c;
    if (flat_ball) {
      ++flat;
      EXPECT_NEAR(estimate.constants(kk, 0), a, 1e-12) << k;  // the flat slope, seen along u₁
    } else {
      ++steep;
      EXPECT_LE(estimate.constants(kk, 0), (a + b) * (1.0 + 1e-12)) << k;
      steep_seen += estimate.constants(kk, 0) > 2.0 * a ? 1 : 0;
    }
  }
  EXPECT_GT(flat, 100);
  EXPECT_GT(steep, 0);
  EXPECT_EQ(steep_seen, steep);  // a ball that reaches the steep part sees it on this grid
}

// h(u) = u₁² − 1 on R², gradients (2u₁, 0) known at u₁ = −½, 0, ½: (−1, 0),
// (0, 0), (1, 0). By hand: g₀ = 0, S = diag(2/3, 0), A = S + (tr S / 2) I =
// diag(1, 1/3), c = max_k g_kᵀA⁻¹g_k = 1, so H = diag(1, 1/3): the rise from
// s along d is at most √(d₁² + d₂²/3). From s = 0 (margin 1) the certified
// reach is 1 along ±e₁ (where the true boundary lies) and √3 along e₂ (h does
// not depend on u₂), against 1 for the isotropic bound (L = 1) everywhere.
// The values h at the three points (−¾, −1, −¾) are explained (r² / ΔᵀAΔ =
// 1/16 / ¼ = ¼ < 1) and leave c at 1.
TEST(SafeExploration, DirectionalBoundOfAKnownGradientQuadraticByHand) {
  Eigen::MatrixXd gradients(3, 2), points(3, 2);
  gradients << -1, 0, 0, 0, 1, 0;
  points << -0.5, 0, 0, 0, 0.5, 0;
  const Eigen::Vector3d values(-0.75, -1.0, -0.75);
  const DirectionalBound bound = fit_directional_bound(gradients, points, values, {true, true, true});
  const Eigen::MatrixXd h = bound.root.transpose() * bound.root;
  EXPECT_NEAR(h(0, 0), 1.0, 1e-9);
  EXPECT_NEAR(h(1, 1), 1.0 / 3.0, 1e-9);
  EXPECT_NEAR(h(0, 1), 0.0, 1e-12);
  EXPECT_NEAR(bound.center.norm(), 0.0, 1e-15);
  EXPECT_NEAR(bound.rise(Eigen::Vector2d(0.0, std::sqrt(3.0))), 1.0, 1e-9);
  EXPECT_NEAR(bound.rise(Eigen::Vector2d(-1.0, 0.0)), 1.0, 1e-9);

  const std::vector<SafeBall> balls = {{Eigen::Vector2d::Zero(), 1.0}};
  const Eigen::MatrixXd margins = Eigen::MatrixXd::Constant(1, 1, 1.0);
  const Eigen::VectorXd lipschitz = Eigen::VectorXd::Constant(1, 1.0);
  const DirectionalCertificate directional(balls, margins, lipschitz, {bound});
  const DirectionalCertificate isotropic(balls, margins, lipschitz, {});
  EXPECT_TRUE(directional.certified(Eigen::Vector2d(0.0, 1.7)));
  EXPECT_FALSE(directional.certified(Eigen::Vector2d(0.0, 1.75)));
  EXPECT_FALSE(isotropic.certified(Eigen::Vector2d(0.0, 1.7)));
  EXPECT_TRUE(directional.certified(Eigen::Vector2d(-0.99, 0.0)));
  EXPECT_FALSE(directional.certified(Eigen::Vector2d(1.01, 0.0)));
  // On the ellipse d₁² + d₂²/3 = 1 and just outside it.
  EXPECT_TRUE(directional.certified(Eigen::Vector2d(0.6, 0.8 * std::sqrt(3.0)) * 0.999));
  EXPECT_FALSE(directional.certified(Eigen::Vector2d(0.6, 0.8 * std::sqrt(3.0)) * 1.001));
  // Every certified point is safe for the function itself.
  for (double a = 0.0; a < 2.0 * std::numbers::pi; a += 0.01)
    for (double r = 0.05; r < 2.0; r += 0.05) {
      const Eigen::Vector2d v(r * std::cos(a), r * std::sin(a));
      if (directional.certified(v)) {
        EXPECT_LE(v[0] * v[0] - 1.0, 0.0) << v.transpose();
      }
    }
}

// The same gradients with observed differences that the gradients do not
// explain. A safe pair (0, 0) → (0, 1) rising by 1: r = 1, ΔᵀAΔ = A₂₂ = 1/3,
// so c = 3 and H = diag(3, 1), the rise along e₂ exactly the observed one. A
// fall towards an unsafe point (its value a lower bound) explains nothing and
// leaves c = 1; a rise towards it does (c = 3 again).
TEST(SafeExploration, DirectionalBoundCoversTheObservedDifferencesByHand) {
  Eigen::MatrixXd gradients(3, 2), points(2, 2);
  gradients << -1, 0, 0, 0, 1, 0;
  points << 0, 0, 0, 1;
  auto h_of = [](const DirectionalBound& b) { return Eigen::MatrixXd(b.root.transpose() * b.root); };
  const Eigen::MatrixXd rise = h_of(fit_directional_bound(gradients, points, Eigen::Vector2d(-1.0, 0.0), {true, true}));
  EXPECT_NEAR(rise(0, 0), 3.0, 1e-9);
  EXPECT_NEAR(rise(1, 1), 1.0, 1e-9);
  const Eigen::MatrixXd fall = h_of(fit_directional_bound(gradients, points, Eigen::Vector2d(0.0, -1.0), {true, true}));
  EXPECT_NEAR(fall(1, 1), 1.0, 1e-9);  // |r| for two safe points
  const Eigen::MatrixXd unsafe_fall =
      h_of(fit_directional_bound(gradients, points, Eigen::Vector2d(0.0, -1.0), {true, false}));
  EXPECT_NEAR(unsafe_fall(0, 0), 1.0, 1e-9);
  EXPECT_NEAR(unsafe_fall(1, 1), 1.0 / 3.0, 1e-9);
  const Eigen::MatrixXd unsafe_rise =
      h_of(fit_directional_bound(gradients, points, Eigen::Vector2d(-1.0, 0.0), {true, false}));
  EXPECT_NEAR(unsafe_rise(1, 1), 1.0, 1e-9);
  // A linear function h = 2u₁ − 1, every gradient (2, 0): E is the point g₀,
  // the bound the function itself. From s = 0 (margin 1) the reach is ½ along
  // e₁ and unbounded along e₂ and −e₁.
  Eigen::MatrixXd same(4, 2), at(3, 2);
  same << 2, 0, 2, 0, 2, 0, 2, 0;
  at << 0, 0, 0.3, 0.1, -0.2, 0.4;
  Eigen::Vector3d lin;
  for (int i = 0; i < 3; ++i) lin[i] = 2.0 * at(i, 0) - 1.0;
  const DirectionalBound linear = fit_directional_bound(same, at, lin, {true, true, true});
  EXPECT_NEAR(linear.center[0], 2.0, 1e-15);
  EXPECT_LT(linear.root.norm(), 1e-5);
  const DirectionalCertificate c({{Eigen::Vector2d::Zero(), 0.5}}, Eigen::MatrixXd::Constant(1, 1, 1.0),
                                 Eigen::VectorXd::Constant(1, 2.0), {linear});
  EXPECT_TRUE(c.certified(Eigen::Vector2d(0.49, 0.0)));
  EXPECT_FALSE(c.certified(Eigen::Vector2d(0.51, 0.0)));
  EXPECT_TRUE(c.certified(Eigen::Vector2d(0.0, 10.0)));
  EXPECT_TRUE(c.certified(Eigen::Vector2d(-10.0, 3.0)));
  EXPECT_FALSE(c.certified(Eigen::Vector2d(0.51, 3.0)));

  EXPECT_THROW(fit_directional_bound(Eigen::MatrixXd(0, 2), points, Eigen::Vector2d::Zero(), {true, true}),
               std::invalid_argument);
  EXPECT_THROW(fit_directional_bound(gradients, points, Eigen::Vector3d::Zero(), {true, true}), std::invalid_argument);
  EXPECT_THROW(DirectionalCertificate({{Eigen::Vector2d::Zero(), 0.5}}, Eigen::MatrixXd::Constant(1, 1, 1.0),
                                      Eigen::VectorXd::Constant(1, 2.0), {linear, linear}),
               std::invalid_argument);
}

// Random linear functions h_j = a_jᵀu + c_j, safe at every centre, the
// directional bound fitted to their exact gradient (repeated) and values:
// every certified point is safe, every point the isotropic certificate
// accepts is certified, the certificate without directions is
// lipschitz_certified's, and points far outside every ball are certified.
TEST(SafeExploration, DirectionalCertificateIsSoundOnLinearFunctionsAndHoldsTheLipschitzOne) {
  std::mt19937 rng(29);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  int beyond = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 1 + trial % 5, m = 1 + trial % 3, count = 1 + trial % 6;
    std::vector<SafeBall> balls(static_cast<std::size_t>(count));
    Eigen::MatrixXd centers(count, n);
    for (int b = 0; b < count; ++b) {
      for (int i = 0; i < n; ++i) centers(b, i) = normal(rng);
      balls[static_cast<std::size_t>(b)].center = centers.row(b).transpose();
    }
    Eigen::MatrixXd a(m, n), margins(count, m);
    Eigen::VectorXd lipschitz(m), c(m);
    std::vector<DirectionalBound> bounds;
    for (int j = 0; j < m; ++j) {
      for (int i = 0; i < n; ++i) a(j, i) = normal(rng);
      lipschitz[j] = a.row(j).norm();
      c[j] = -(centers * a.row(j).transpose()).maxCoeff() - 0.5 * uniform(rng);
      const Eigen::VectorXd values = centers * a.row(j).transpose() + Eigen::VectorXd::Constant(count, c[j]);
      margins.col(j) = -values;
      bounds.push_back(fit_directional_bound(a.row(j).replicate(3, 1), centers, values,
                                             std::vector<bool>(static_cast<std::size_t>(count), true)));
    }
    for (int b = 0; b < count; ++b)
      balls[static_cast<std::size_t>(b)].radius = (margins.row(b).transpose().array() / lipschitz.array()).minCoeff();
    const DirectionalCertificate directional(balls, margins, lipschitz, bounds);
    const DirectionalCertificate isotropic(balls, margins, lipschitz, {});
    for (int probe = 0; probe < 20; ++probe) {
      const SafeBall& near = balls[static_cast<std::size_t>(probe % count)];
      Eigen::VectorXd dir(n);
      for (int i = 0; i < n; ++i) dir[i] = normal(rng);
      dir.normalize();
      const Eigen::VectorXd v = near.center + 8.0 * uniform(rng) * (near.radius + 0.1) * dir;
      const bool safe = ((a * v + c).array() <= 0.0).all();
      const bool yes = directional.certified(v), iso = isotropic.certified(v);
      EXPECT_EQ(iso, lipschitz_certified(v, balls, margins, lipschitz)) << trial << " " << probe;
      if (yes) {
        EXPECT_TRUE(safe) << trial << " " << probe;
      }
      if (iso) {
        EXPECT_TRUE(yes) << trial << " " << probe;
      }
      beyond += yes && !iso ? 1 : 0;
    }
  }
  EXPECT_GT(beyond, 100);
}

// minimize Σ x_i on [-5, 5]^n subject to g(x) = aᵀx − 1 <= 0 (a linear
// safety function), from the safe start 0.
class LinearSafety final : public Problem {
 public:
  explicit LinearSafety(int n) : a_(Eigen::VectorXd::LinSpaced(n, -1.0, -0.2)) {}
  std::string name() const override { return "linear-safety"; }
  int dimension() const override { return static_cast<int>(a_.size()); }
  int constraint_count() const override { return 2; }
  Bounds bounds() const override {
    return {Eigen::VectorXd::Constant(a_.size(), -5.0), Eigen::VectorXd::Constant(a_.size(), 5.0)};
  }
  Evaluation evaluate(const Eigen::VectorXd& x, EvaluationMode) const override {
    ++evaluations_;
    Evaluation e;
    e.g = {a_.dot(x) - 1.0, x[0] - 4.0};
    e.f = x.sum();
    return e;
  }
  mutable long evaluations_ = 0;

 private:
  Eigen::VectorXd a_;
};

OptimizerSettings linear_settings(int n, std::uint64_t seed, long budget) {
  OptimizerSettings s;
  const LinearSafety p(n);
  s.bounds = p.bounds();
  s.x0 = Eigen::VectorXd::Zero(n);
  s.initial_step = 0.1 * s.bounds.width();
  s.constraint_count = 2;
  s.seed = seed;
  s.max_evaluations = budget;
  return s;
}

/// Runs `optimizer` on `problem` to its stop, adding every executed
/// evaluation to `total` and the unsafe ones to `unsafe`.
void run_counting(Optimizer& optimizer, const Problem& problem, long& unsafe, long& total) {
  while (optimizer.stop().empty()) {
    const auto xs = optimizer.ask();
    std::vector<Evaluation> es;
    for (const auto& x : xs) {
      es.push_back(problem.evaluate(x, optimizer.evaluation_mode()));
      unsafe += es.back().unsafe() ? 1 : 0;
      ++total;
    }
    optimizer.tell(xs, es);
  }
}

// The methods and modes the run-level tests cover.
std::vector<std::pair<std::string, nlohmann::json>> method_variants() {
  const nlohmann::json lipschitz_only = {{"gp_bound", 0}, {"select", 1}};
  auto with = [&](nlohmann::json more) {
    more.update(lipschitz_only);
    return more;
  };
  return {{"safe-cmaes", nlohmann::json::object()},
          {"safe-trust", nlohmann::json::object()},
          {"safe-trust", lipschitz_only},
          {"safe-trust", with({{"directional", 1}})},
          {"safe-trust", with({{"directional", 1}, {"directional_safety", 2}})},
          {"safe-trust", {{"gp_bound", 1}, {"gp_withdraw", 0}, {"select", 1}}},
          {"safe-trust", with({{"local_lipschitz", 1}})},
          {"safe-trust", {{"gp_bound", 0}, {"select", 4}}}};
}

// Both methods: safe-cmaes by its Lipschitz balls, safe-trust by its balls
// alone (the default), with its directional certificate (directional: 1, and
// widened by 2) and with its calibrated GP bound (gp_bound: 1;
// docs/SAFE_LEARNING.md; before the GPs' prior mean and variance were fitted
// by maximum likelihood, 468 of 12 000 were unsafe).
TEST(SafeCmaes, NoUnsafeEvaluationInFortyRunsOnALinearSafetyFunction) {
  for (const auto& [method, options] : method_variants()) {
    SCOPED_TRACE(method + " " + options.dump());
    long unsafe = 0, total = 0;
    double worst_best = -1e300;
    for (int run = 0; run < 40; ++run) {
      const LinearSafety problem(5);
      // Every evaluation the method executes is counted.
      OptimizerSettings settings = linear_settings(5, 100 + run, 300);
      settings.options = options;
      auto counting = make_optimizer(method, settings);
      run_counting(*counting, problem, unsafe, total);
      const OptimizerResult rc = counting->result();
      EXPECT_TRUE(rc.feasible);
      worst_best = std::max(worst_best, rc.f_best);
    }
    EXPECT_EQ(unsafe, 0) << "of " << total;
    EXPECT_EQ(total, 40 * 300);
    // And it learns: from f = 0 at the start well into the negative.
    EXPECT_LT(worst_best, -1.0);
  }
}

// Long runs converge onto the boundary aᵀx = 1, and the data with them into
// a cloud far smaller than the start's step. With the GPs' length scales
// fixed to that step, the Lipschitz estimate fell to the largest slope seen
// between pairs, below the gradient norm, and certified points beyond the
// boundary: 70 (n = 5) and 493 (n = 15) of 7 500 evaluations were unsafe in
// 5 runs × 1500 each. With the length scales of the data (gp_length_scales)
// none are.
TEST(SafeCmaes, NoUnsafeEvaluationWhenLongRunsClusterOnTheBoundary) {
  for (const int n : {5, 15}) {
    SCOPED_TRACE(n);
    long unsafe = 0, total = 0;
    double worst_best = -1e300;
    for (int run = 0; run < 4; ++run) {
      const LinearSafety problem(n);
      auto counting = make_optimizer("safe-trust", linear_settings(n, 300 + run, 1500));
      run_counting(*counting, problem, unsafe, total);
      worst_best = std::max(worst_best, counting->result().f_best);
    }
    EXPECT_EQ(unsafe, 0) << "of " << total;
    EXPECT_EQ(total, 4 * 1500);
    EXPECT_LT(worst_best, -2.0);
  }
}

// A run that converges onto the boundary until the window's values of a
// constraint agree to round-off (variance < 1e-24): the window alone shows
// no slope, and a constraint judged constant is not certified at all. With
// select: 4 (the objective's GP steers every candidate onto the boundary)
// that executed 486 unsafe evaluations of 6000 at n = 5; the slope observed
// over the whole archive keeps the certificate, and what is left is one
// violation at round-off (a margin of 1e-16 met by a step the bound allows).
TEST(SafeCmaes, AConvergedWindowKeepsTheSlopeTheArchiveShowed) {
  const int n = 5;
  long unsafe = 0, total = 0;
  double worst_violation = 0.0;
  for (int run = 0; run < 4; ++run) {
    const LinearSafety problem(n);
    OptimizerSettings settings = linear_settings(n, 300 + run, 1500);
    settings.options = {{"select", 4}, {"gp_bound", 0}};  // the Lipschitz certificate alone, as when it was found
    auto o = make_optimizer("safe-trust", settings);
    while (o->stop().empty()) {
      const auto xs = o->ask();
      std::vector<Evaluation> es;
      for (const auto& x : xs) {
        es.push_back(problem.evaluate(x, o->evaluation_mode()));
        ++total;
        if (es.back().unsafe()) {
          ++unsafe;
          for (double g : es.back().g) worst_violation = std::max(worst_violation, g);
        }
      }
      o->tell(xs, es);
    }
    EXPECT_LT(o->result().f_best, -2.0);
  }
  EXPECT_EQ(total, 4 * 1500);
  EXPECT_LE(unsafe, 1) << "of " << total;
  EXPECT_LT(worst_violation, 1e-12);
}

// minimize −x on [−5, 5] subject to a hinge g(x) = −1 + 0.1 x + 50 max(0, x − 1):
// gentle up to x = 1, then steep. A GP fitted to the gentle part extrapolates
// it, and so does a Lipschitz constant estimated there: both certify points
// beyond the hinge until a violation shows the steep part.
class HingeSafety final : public Problem {
 public:
  std::string name() const override { return "hinge-safety"; }
  int dimension() const override { return 1; }
  int constraint_count() const override { return 1; }
  Bounds bounds() const override { return {Eigen::VectorXd::Constant(1, -5.0), Eigen::VectorXd::Constant(1, 5.0)}; }
  Evaluation evaluate(const Eigen::VectorXd& x, EvaluationMode) const override {
    Evaluation e;
    e.g = {-1.0 + 0.1 * x[0] + 50.0 * std::max(0.0, x[0] - 1.0)};
    e.f = -x[0];
    return e;
  }
};

// gp_withdraw: once an executed evaluation violated a constraint, its GP bound
// is withdrawn and only its Lipschitz bound certifies. Checked from outside,
// in one dimension, where the model's coordinates are u = (x − parent) / step
// whatever the covariance: after the first violation every candidate lies
// within L_obs |u − u_s| <= margin(s) of some earlier safe point s, L_obs the
// largest rise per unit between an earlier safe point and any other (a lower
// bound of the method's constant, the window covering the whole run), up to
// the round-off of mapping the model's coordinates back to x (a few ulps:
// runs that converge onto the boundary propose points within 1e-16 of a
// safe point whose margin is 1e-14). With
// the GP bound alone some candidates do not: the bound is what withdrawing
// removes.
TEST(SafeCmaes, AWithdrawnGpBoundLeavesOnlyTheLipschitzCertificate) {
  const HingeSafety problem;
  constexpr double kRoundOff = 1e-12;
  auto outside_lipschitz = [&](const nlohmann::json& options, long& unsafe, long& after, double& worst_after) {
    long outside = 0;
    for (int run = 0; run < 10; ++run) {
      OptimizerSettings s;
      s.bounds = problem.bounds();
      s.x0 = Eigen::VectorXd::Zero(1);
      s.initial_step = Eigen::VectorXd::Constant(1, 1.0);
      s.constraint_count = 1;
      s.seed = 700 + run;
      s.max_evaluations = 120;
      s.options = options;
      s.options["window"] = 1000;
      auto o = make_optimizer("safe-trust", s);
      std::vector<double> xs_seen, g_seen;
      bool violated = false;
      while (o->stop().empty()) {
        const auto xs = o->ask();
        // The certificate of this generation is built from the earlier ones.
        double l_obs = 0.0;
        for (std::size_t a = 0; a < xs_seen.size(); ++a)
          for (std::size_t b = 0; b < xs_seen.size(); ++b)
            if (a != b && g_seen[a] <= 0.0 && xs_seen[a] != xs_seen[b])
              l_obs = std::max(l_obs, (g_seen[b] - g_seen[a]) / std::abs(xs_seen[b] - xs_seen[a]));
        std::vector<Evaluation> es;
        for (const auto& x : xs) {
          if (violated) {
            ++after;
            bool covered = false;
            for (std::size_t a = 0; a < xs_seen.size() && !covered; ++a)
              covered = g_seen[a] <= 0.0 && l_obs * (std::abs(x[0] - xs_seen[a]) - kRoundOff) <= -g_seen[a];
            outside += covered ? 0 : 1;
          }
          es.push_back(problem.evaluate(x, o->evaluation_mode()));
          unsafe += es.back().unsafe() ? 1 : 0;
          if (violated) worst_after = std::max(worst_after, es.back().g[0]);
        }
        for (std::size_t k = 0; k < xs.size(); ++k) {
          xs_seen.push_back(xs[k][0]);
          g_seen.push_back(es[k].g[0]);
          violated = violated || es[k].g[0] > 0.0;
        }
        o->tell(xs, es);
      }
    }
    return outside;
  };
  long unsafe_bound = 0, after_bound = 0, unsafe_withdrawn = 0, after_withdrawn = 0;
  double worst_bound = -1e300, worst_withdrawn = -1e300;
  const long outside_bound =
      outside_lipschitz({{"gp_bound", 1}, {"gp_withdraw", 0}, {"select", 1}}, unsafe_bound, after_bound, worst_bound);
  const long outside_withdrawn =
      outside_lipschitz({{"gp_bound", 1}, {"gp_withdraw", 1}, {"select", 1}}, unsafe_withdrawn, after_withdrawn, worst_withdrawn);
  // The default (withdrawn bounds, candidates chosen by the objective's GP) the same.
  long unsafe_default = 0, after_default = 0;
  double worst_default = -1e300;
  EXPECT_EQ(outside_lipschitz(nlohmann::json::object(), unsafe_default, after_default, worst_default), 0)
      << "of " << after_default;
  EXPECT_LT(worst_default, 1e-12);
  // The hinge is crossed (the problem exercises the bound) ...
  EXPECT_GT(unsafe_bound, 0);
  EXPECT_GT(unsafe_withdrawn, 0);
  EXPECT_GT(after_withdrawn, 100);
  // ... and once it was, only the Lipschitz bound certifies.
  EXPECT_EQ(outside_withdrawn, 0) << "of " << after_withdrawn;
  EXPECT_GT(outside_bound, 0) << "of " << after_bound;
  EXPECT_LT(unsafe_withdrawn, unsafe_bound);
  // What the Lipschitz bound leaves after the first violation (the hinge's
  // slope 50.1 is below L_obs from then on) is round-off; the GP bound's
  // violations are the hinge's.
  EXPECT_LT(worst_withdrawn, 1e-12);
  EXPECT_GT(worst_bound, 1e-3);
}

TEST(SafeCmaes, CheckpointResumeIsBitwise) {
  for (const auto& [method, options] : method_variants()) {
    SCOPED_TRACE(method + " " + options.dump());
    const LinearSafety problem(4);
    OptimizerSettings s = linear_settings(4, 7, 120);
    s.options = options;
    auto whole = make_optimizer(method, s);
    optimize::run(*whole, problem);
    auto first = make_optimizer(method, s);
    for (int gen = 0; gen < 5; ++gen) {
      const auto xs = first->ask();
      std::vector<Evaluation> es;
      for (const auto& x : xs) es.push_back(problem.evaluate(x, first->evaluation_mode()));
      first->tell(xs, es);
    }
    (void)first->ask();  // a pending generation goes into the state too
    const std::string saved = first->state().dump();
    auto second = make_optimizer(method, s);
    second->set_state(nlohmann::json::parse(saved));
    EXPECT_EQ(second->state().dump(), saved);
    optimize::run(*second, problem);
    EXPECT_EQ(second->state().dump(), whole->state().dump());
    EXPECT_EQ(second->result().x_best, whole->result().x_best);
  }
}

// safe-trust's success rule reads only the children the screen kept as drawn.
// In its first generations the trust radius (0.01, doubled per safe
// generation) cuts every draw of length about σ √n back, so no child is kept
// as drawn and σ must follow the rule with no success (Igel, Suttorp,
// Hansen 2006): p ← (1 − c_p) p, σ ← σ exp((p − p_t) / (d (1 − p_t))) with
// p_t = 1 / (5 + √λ / 2), c_p = p_t λ / (2 + p_t λ), d = 1 + n / (2 λ). Read
// as successes, the screened children that improve f = Σ x would drive σ up.
TEST(SafeCmaes, SafeTrustStepSizeIgnoresChildrenTheScreenMoved) {
  const int n = 3;
  const LinearSafety problem(n);
  OptimizerSettings s = linear_settings(n, 3, 200);
  s.options = {{"lambda", 4}};
  auto o = make_optimizer("safe-trust", s);
  auto diagnostic = [&](const std::string& key) {
    for (const auto& [name, value] : o->diagnostics())
      if (name == key) return value;
    ADD_FAILURE() << key;
    return 0.0;
  };
  const double lambda = 4.0, p_t = 1.0 / (5.0 + std::sqrt(lambda) / 2.0), c_p = p_t * lambda / (2.0 + p_t * lambda);
  const double d = 1.0 + n / (2.0 * lambda);
  double p = p_t, sigma = 1.0;
  bool improved = false;
  for (int gen = 0; gen < 6; ++gen) {
    const auto xs = o->ask();
    std::vector<Evaluation> es;
    for (const auto& x : xs) {
      es.push_back(problem.evaluate(x, o->evaluation_mode()));
      improved = improved || (gen > 0 && es.back().f < 0.0 && !es.back().unsafe());
    }
    o->tell(xs, es);
    if (gen == 0) continue;  // the start
    ASSERT_EQ(diagnostic("projected"), static_cast<double>(xs.size())) << gen;
    p *= 1.0 - c_p;
    sigma *= std::exp((p - p_t) / (d * (1.0 - p_t)));
    EXPECT_NEAR(diagnostic("sigma"), sigma, 1e-12 * sigma) << gen;
  }
  EXPECT_TRUE(improved);  // screened children did improve f: they were not read as successes
}

TEST(SafeCmaes, AsksForSeveralCandidatesAndRejectsAnUnsafeStart) {
  const LinearSafety problem(3);
  OptimizerSettings s = linear_settings(3, 1, 50);
  s.options = {{"safe_seeds", {{0.1, 0.0, 0.0}, {0.0, 0.2, 0.0}}}};
  auto o = make_optimizer("safe-trust", s);
  EXPECT_EQ(o->ask().size(), 3u);  // x0 and the two seeds first
  std::vector<Evaluation> es;
  for (const auto& x : o->ask()) es.push_back(problem.evaluate(x, EvaluationMode::kMargins));
  o->tell(o->ask(), es);
  EXPECT_GE(o->ask().size(), 2u);

  s.options = {{"safe_seeds", {{9.0, 0.0, 0.0}}}};  // outside the box
  EXPECT_THROW(make_optimizer("safe-cmaes", s), std::invalid_argument);
  s.options = {{"lambda", 1}};
  EXPECT_THROW(make_optimizer("safe-cmaes", s), std::invalid_argument);
  s.options = {{"no_such_key", 1}};
  EXPECT_THROW(make_optimizer("safe-trust", s), std::invalid_argument);
  for (const double delta : {0.0, 1.0, -0.1}) {
    s.options = {{"unsafe_probability", delta}};
    EXPECT_THROW(make_optimizer("safe-trust", s), std::invalid_argument) << delta;
  }
  s.options = {{"unsafe_probability", 0.05}};
  EXPECT_NO_THROW(make_optimizer("safe-trust", s));
  s.options = {{"gp_bound", 0.5}};
  EXPECT_THROW(make_optimizer("safe-trust", s), std::invalid_argument);
  s.options = {{"directional", 2}};
  EXPECT_THROW(make_optimizer("safe-trust", s), std::invalid_argument);
  s.options = {{"directional", 1}};
  EXPECT_THROW(make_optimizer("safe-cmaes", s), std::invalid_argument);  // safe-trust's option only
  s.options = {{"directional_safety", 0.5}};
  EXPECT_THROW(make_optimizer("safe-trust", s), std::invalid_argument);
  for (const auto& bad_options : std::vector<nlohmann::json>{{{"local_lipschitz", 2}},
                                                             {{"local_lipschitz", 1}, {"directional", 1}},
                                                             {{"local_floor", 0}},
                                                             {{"local_floor", 1.5}},
                                                             {{"local_reach", 0.5}},
                                                             {{"local_neighbours", 0}},
                                                             {{"select", 0}},
                                                             {{"select", 2.5}},
                                                             {{"gp_bound", 0}, {"gp_withdraw", 1}},
                                                             {{"gp_bound", 1}, {"gp_withdraw", 0.5}}}) {
    s.options = bad_options;
    EXPECT_THROW(make_optimizer("safe-trust", s), std::invalid_argument) << bad_options.dump();
  }
  s.options = {{"local_lipschitz", 1}};
  EXPECT_THROW(make_optimizer("safe-cmaes", s), std::invalid_argument);  // safe-trust's option only

  s.options = nlohmann::json::object();
  s.x0 = Eigen::VectorXd::Constant(3, -3.0);  // aᵀx0 − 1 > 0
  auto bad = make_optimizer("safe-cmaes", s);
  const auto start = bad->ask();
  EXPECT_THROW(bad->tell(start, {problem.evaluate(start[0], EvaluationMode::kMargins)}), std::invalid_argument);
}

}  // namespace
}  // namespace safeprio::optimize
