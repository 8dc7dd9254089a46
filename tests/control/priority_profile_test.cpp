#include "safeprio/control/priority_profile.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace safeprio::control {
namespace {

TEST(AuthorsSigmoid, Endpoints) {
  EXPECT_EQ(authors_sigmoid(0.0), 0.0);  // π = 0 switches a task off exactly
  const double offset = 1.0 / (1.0 + std::exp(6.0));
  EXPECT_NEAR(authors_sigmoid(1e3), 1.0 - offset, 1e-15);
  EXPECT_NEAR(authors_sigmoid(-1e3), -offset, 1e-15);
  EXPECT_NEAR(authors_sigmoid(6.0), 0.5 - offset, 1e-15);
  EXPECT_NEAR(authors_sigmoid(14.0), 1.0 / (1.0 + std::exp(-8.0)) - offset, 1e-15);  // box corner
  EXPECT_NEAR(1.0 - offset, 0.9975273768, 1e-9);
}

TEST(PriorityProfile, DefaultCentresAndWidthForTwentySeconds) {
  const PriorityProfile profile(3, 5, 20.0);
  EXPECT_EQ(profile.parameter_count(), 15);
  EXPECT_DOUBLE_EQ(profile.width_s(), 2.5);
  for (int k = 0; k < 5; ++k) EXPECT_DOUBLE_EQ(profile.centres_s()(k), 5.0 * k);
}

TEST(PriorityProfile, HandComputedRbfValues) {
  PriorityProfile profile(1, 5, 20.0);
  // At t = 2.5 s the distances in widths are 1, −1, −3, −5, −7.
  const double psi[5] = {std::exp(-0.5), std::exp(-0.5), std::exp(-4.5), std::exp(-12.5), std::exp(-24.5)};
  const double sum = psi[0] + psi[1] + psi[2] + psi[3] + psi[4];
  Eigen::VectorXd w(5);
  profile.basis(2.5, w);
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(w(k), psi[k] / sum, 1e-15);

  const Eigen::VectorXd pi = (Eigen::VectorXd(5) << 14, -3, 2, 7, 0).finished();
  profile.set_parameters(pi);
  double r = 0;
  for (int k = 0; k < 5; ++k) r += pi(k) * psi[k] / sum;
  Eigen::VectorXd alpha(1);
  profile.evaluate(2.5, alpha);
  EXPECT_NEAR(alpha(0), 1.0 / (1.0 + std::exp(-(r - 6))) - 1.0 / (1.0 + std::exp(6)), 1e-14);
  EXPECT_NEAR(r, ((14 - 3) * 0.6065306597126334 + 2 * 0.011108996538242306 + 7 * 3.726653172078671e-06) / sum, 1e-12);
}

TEST(PriorityProfile, ConstantParametersGiveConstantPriorityAndAreTaskMajor) {
  PriorityProfile profile(3, 5, 20.0);
  Eigen::VectorXd pi(15);
  pi << 0, 0, 0, 0, 0, 14, 14, 14, 14, 14, -2, -2, -2, -2, -2;  // the RB start, third task negative
  profile.set_parameters(pi);
  Eigen::VectorXd alpha(3);
  for (double t : {0.0, 1.234, 7.5, 20.0, 25.0}) {
    profile.evaluate(t, alpha);
    EXPECT_EQ(alpha(0), 0.0);
    EXPECT_NEAR(alpha(1), authors_sigmoid(14.0), 1e-14);
    EXPECT_NEAR(alpha(2), authors_sigmoid(-2.0), 1e-14);
  }
}

TEST(PriorityProfile, BasisStaysNormalizedFarFromEveryCentre) {
  const PriorityProfile profile(1, 5, 20.0, 0.01);  // Gaussians underflow without the shift
  Eigen::VectorXd w(5);
  profile.basis(2.5, w);
  EXPECT_TRUE(w.allFinite());
  EXPECT_NEAR(w.sum(), 1.0, 1e-15);
  EXPECT_NEAR(w(0), 0.5, 1e-12);  // equidistant from the centres at 0 and 5
  EXPECT_NEAR(w(1), 0.5, 1e-12);
}

// The cached grid must give evaluate's bits at every step, cached or not, and
// outside the grid (a longer rollout) fall back to the same computation.
TEST(PriorityProfile, TimeGridGivesTheBitsOfEvaluateAtEveryStep) {
  const double dt = 0.001;
  const int steps = 5000;
  for (const int n_rbf : {5, 7}) {
    for (const bool cached : {true, false}) {
      PriorityProfile direct(3, n_rbf, steps * dt);
      PriorityProfile gridded(3, n_rbf, steps * dt);
      Eigen::VectorXd params(3 * n_rbf);
      for (int i = 0; i < params.size(); ++i) params(i) = 12.0 * std::sin(1.7 * i + 0.3);
      direct.set_parameters(params);
      gridded.set_parameters(params);
      // Not cached: a grid of more values than the cache holds.
      gridded.set_time_grid(cached ? steps : static_cast<int>(PriorityProfile::kMostGridValues / n_rbf) + 1, dt);
      Eigen::VectorXd a(3), b(3);
      int differing = 0;
      for (int k = -2; k < steps + 3; ++k) {
        direct.evaluate(k * dt, a);
        gridded.evaluate_step(k, b);
        for (int i = 0; i < 3; ++i) differing += a(i) != b(i) ? 1 : 0;
      }
      EXPECT_EQ(differing, 0) << n_rbf << " RBFs, cached " << cached;
      // The grid holds the basis, not the parameters: new parameters apply at once.
      gridded.set_parameters(-params);
      direct.set_parameters(-params);
      direct.evaluate(1234 * dt, a);
      gridded.evaluate_step(1234, b);
      EXPECT_EQ(a, b);
    }
  }
  PriorityProfile profile(1, 5, 5.0);
  EXPECT_THROW(profile.set_time_grid(10, 0.0), std::invalid_argument);
  EXPECT_THROW(profile.set_time_grid(-1, 0.001), std::invalid_argument);
}

// A task whose parameters are all (±)zero skips its dot product and sigmoid:
// its α must still be, bit for bit, σ(Σ w_k ψ_k) computed here from the
// basis, and a task with a single nonzero parameter must not be skipped.
TEST(PriorityProfile, AZeroTaskHasTheBitsOfItsSigmoid) {
  const double dt = 0.001;
  const int steps = 2000, n_rbf = 5;
  PriorityProfile profile(3, n_rbf, steps * dt);
  profile.set_time_grid(steps, dt);
  Eigen::VectorXd params = Eigen::VectorXd::Zero(3 * n_rbf);
  params(n_rbf + 1) = -0.0;  // task 1: a negative zero among zeros
  params(2 * n_rbf + 3) = 1e-6;  // task 2: one small nonzero weight
  Eigen::VectorXd alpha(3), psi(n_rbf);
  for (const double sign : {1.0, -1.0}) {
    profile.set_parameters(sign * params);
    int differing = 0;
    for (int k = 0; k < steps; k += 7) {
      profile.evaluate_step(k, alpha);
      profile.basis(k * dt, psi);
      for (int i = 0; i < 3; ++i) {
        const double expected = authors_sigmoid((sign * params).segment(i * n_rbf, n_rbf).dot(psi));
        differing += alpha(i) != expected ? 1 : 0;
      }
    }
    EXPECT_EQ(differing, 0);
    EXPECT_EQ(alpha(0), 0.0);
    EXPECT_EQ(alpha(1), 0.0);
  }
  // Task 2 is on: σ(r) − σ(0) ≈ σ'(0) r with σ'(0) = e⁻⁶ / (1 + e⁻⁶)².
  profile.set_parameters(params);
  profile.evaluate_step(1500, alpha);  // t = 1.5 s, next to the centre at 1.5 s
  profile.basis(1.5, psi);
  EXPECT_GT(alpha(2), 0.0);
  const double slope = std::exp(-6.0) / std::pow(1.0 + std::exp(-6.0), 2);
  EXPECT_NEAR(alpha(2) / (1e-6 * psi(3)), slope, 1e-4 * slope);
  // New parameters reset the skip: task 0 on.
  params(0) = 3.0;
  profile.set_parameters(params);
  profile.evaluate(0.0, alpha);
  profile.basis(0.0, psi);
  EXPECT_EQ(alpha(0), authors_sigmoid(3.0 * psi(0)));
  EXPECT_GT(alpha(0), 0.0);
}

TEST(PriorityProfile, RejectsBadInput) {
  EXPECT_THROW(PriorityProfile(0, 5, 20.0), std::invalid_argument);
  EXPECT_THROW(PriorityProfile(1, 0, 20.0), std::invalid_argument);
  EXPECT_THROW(PriorityProfile(1, 5, 0.0), std::invalid_argument);
  PriorityProfile profile(2, 5, 20.0);
  EXPECT_THROW(profile.set_parameters(Eigen::VectorXd::Zero(9)), std::invalid_argument);
  EXPECT_THROW(profile.set_parameters(Eigen::VectorXd::Constant(10, NAN)), std::invalid_argument);
}

}  // namespace
}  // namespace safeprio::control
