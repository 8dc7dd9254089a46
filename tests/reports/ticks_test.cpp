#include "safeprio/reports/ticks.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace safeprio::reports {
namespace {

// Step = m · 10^k with m ∈ {1, 2, 5}.
bool is_one_two_five(double step) {
  const double k = std::floor(std::log10(step) + 1e-12);
  const double m = step / std::pow(10.0, k);
  return std::abs(m - 1) < 1e-9 || std::abs(m - 2) < 1e-9 || std::abs(m - 5) < 1e-9;
}

TEST(Ticks, NiceStepFollowsTheOneTwoFiveRule) {
  EXPECT_DOUBLE_EQ(nice_step(10.0, 5), 2.0);
  EXPECT_DOUBLE_EQ(nice_step(1.0, 4), 0.5);
  EXPECT_DOUBLE_EQ(nice_step(0.07, 7), 0.01);
  EXPECT_DOUBLE_EQ(nice_step(3000.0, 3), 1000.0);
  EXPECT_THROW(nice_step(0.0, 5), std::invalid_argument);
  EXPECT_THROW(nice_step(std::nan(""), 5), std::invalid_argument);
}

TEST(Ticks, ExpandedLinearTicksCoverTheDataWithNiceEvenSteps) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> exponent(-6, 6), u(-1, 1);
  for (int trial = 0; trial < 2000; ++trial) {
    const double scale = std::pow(10.0, exponent(rng));
    double a = u(rng) * scale, b = u(rng) * scale;
    if (a > b) std::swap(a, b);
    const int target = 2 + trial % 7;
    const AxisTicks t = linear_ticks({a, b}, target, true);
    ASSERT_GE(t.values.size(), 2u) << a << " " << b;
    EXPECT_LE(t.values.front(), a + 1e-12 * scale);
    EXPECT_GE(t.values.back(), b - 1e-12 * scale);
    EXPECT_DOUBLE_EQ(t.limits.lo, t.values.front());
    EXPECT_DOUBLE_EQ(t.limits.hi, t.values.back());
    const double step = t.values[1] - t.values[0];
    EXPECT_TRUE(is_one_two_five(step)) << step;
    for (std::size_t i = 1; i < t.values.size(); ++i) EXPECT_NEAR(t.values[i] - t.values[i - 1], step, 1e-9 * step);
    EXPECT_LE(static_cast<int>(t.values.size()) - 1, target + 1) << "too many intervals for target " << target;
    EXPECT_EQ(t.labels.size(), t.values.size());
  }
}

TEST(Ticks, FixedLimitsKeepOnlyTicksInside) {
  const AxisTicks t = linear_ticks({0.13, 0.87}, 4, false);
  EXPECT_DOUBLE_EQ(t.limits.lo, 0.13);
  EXPECT_DOUBLE_EQ(t.limits.hi, 0.87);
  for (double v : t.values) {
    EXPECT_GE(v, 0.13);
    EXPECT_LE(v, 0.87);
  }
  EXPECT_EQ(t.labels.front(), "0.2");
}

TEST(Ticks, ConstantDataGetsAnAxisAroundIt) {
  const AxisTicks t = linear_ticks({5.0, 5.0}, 5, true);
  EXPECT_LT(t.limits.lo, 5.0);
  EXPECT_GT(t.limits.hi, 5.0);
  const AxisTicks z = linear_ticks({0.0, 0.0}, 5, true);
  EXPECT_LT(z.limits.lo, 0.0);
  EXPECT_GT(z.limits.hi, 0.0);
}

TEST(Ticks, LabelsHaveTheDecimalsTheStepNeedsAndNoNegativeZero) {
  const AxisTicks t = linear_ticks({-1.0, 1.0}, 4, true);
  ASSERT_EQ(t.labels.size(), 5u);
  EXPECT_EQ(t.labels[0], "-1.0");
  EXPECT_EQ(t.labels[2], "0.0");
  EXPECT_EQ(format_tick(-1e-17, 0.1, false), "0.0");
  EXPECT_EQ(format_tick(250, 50, false), "250");
  EXPECT_EQ(format_tick(2.5e6, 5e5, false), "2.5e6");
  EXPECT_EQ(format_tick(-3, 1, true), "\u22123");
}

TEST(Ticks, LogTicksArePowersOfTenCoveringTheData) {
  const AxisTicks t = log_ticks({3e-7, 42.0}, 8, true);
  EXPECT_DOUBLE_EQ(t.limits.lo, 1e-7);
  EXPECT_DOUBLE_EQ(t.limits.hi, 100.0);
  ASSERT_FALSE(t.values.empty());
  for (double v : t.values) {
    const double e = std::log10(v);
    EXPECT_NEAR(e, std::round(e), 1e-12);
  }
  EXPECT_LE(t.values.front(), 1e-6);
  EXPECT_GE(t.values.back(), 10.0);
  EXPECT_EQ(format_power_of_ten(-3, false), "1e-3");
  EXPECT_EQ(format_power_of_ten(-12, true), "10\u207b\u00b9\u00b2");
  EXPECT_THROW(log_ticks({0.0, 1.0}, 5, true), std::invalid_argument);
}

TEST(Ticks, ManyDecadesAreLabelledEveryKthAtMultiplesOfK) {
  const AxisTicks t = log_ticks({1e-12, 1e4}, 5, true);
  ASSERT_GE(t.values.size(), 2u);
  const int every = static_cast<int>(std::lround(std::log10(t.values[1] / t.values[0])));
  EXPECT_GT(every, 1);
  for (double v : t.values) EXPECT_EQ(static_cast<int>(std::lround(std::log10(v))) % every, 0);
  EXPECT_LE(t.values.size(), 6u);
}

}  // namespace
}  // namespace safeprio::reports
