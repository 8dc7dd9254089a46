// sin_cos against glibc's sin and cos (within 1 ulp of the exact values):
// the largest difference, in units in the last place of glibc's result,
// over a dense grid of joint angles, the neighbourhoods of the multiples of
// π/2 where the argument reduction cancels, and the far range up to 10⁵.
#include "safeprio/engine/model/sin_cos.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

namespace safeprio::engine {
namespace {

// |a − b| in units of the last place of b (the spacing of doubles at b; at
// zero, the smallest normal spacing so an exact zero is not divided by 0).
double ulps(double a, double b) {
  const double spacing =
      std::max(std::nextafter(std::abs(b), std::numeric_limits<double>::infinity()) - std::abs(b),
               std::numeric_limits<double>::denorm_min());
  return std::abs(a - b) / spacing;
}

struct Worst {
  double sin_ulps = 0.0, cos_ulps = 0.0;
  void check(double x) {
    double s, c;
    sin_cos(x, s, c);
    sin_ulps = std::max(sin_ulps, ulps(s, std::sin(x)));
    cos_ulps = std::max(cos_ulps, ulps(c, std::cos(x)));
  }
};

TEST(SinCos, WithinOneAndAHalfUlpOfGlibcOverJointAngles) {
  Worst worst;
  for (int i = -2000000; i <= 2000000; ++i) worst.check(i * 1e-5);  // [−20, 20] rad in 10 µrad steps
  std::printf("[−20, 20]: sin %.2f ulp, cos %.2f ulp\n", worst.sin_ulps, worst.cos_ulps);
  EXPECT_LE(worst.sin_ulps, 1.5);  // measured 1.00 for both
  EXPECT_LE(worst.cos_ulps, 1.5);
}

TEST(SinCos, WithinThreeUlpNearTheMultiplesOfHalfPiAndFarOut) {
  Worst worst;
  for (int k = -200; k <= 200; ++k) {
    double x = k * (M_PI / 2);
    for (int step = 0; step < 64; ++step) {  // the doubles around k π/2, where sin or cos is tiny
      worst.check(x);
      x = std::nextafter(x, 1e9);
    }
    for (double d : {1e-12, 1e-9, 1e-6, 1e-3}) {
      worst.check(k * (M_PI / 2) + d);
      worst.check(k * (M_PI / 2) - d);
    }
  }
  std::mt19937_64 gen(3);
  std::uniform_real_distribution<double> far(-1e5, 1e5);
  for (int i = 0; i < 200000; ++i) worst.check(far(gen));
  std::printf("near k pi/2 and up to 1e5: sin %.2f ulp, cos %.2f ulp\n", worst.sin_ulps, worst.cos_ulps);
  // Measured 2.00: far out, the rounding of the reduced argument adds an ulp.
  EXPECT_LE(worst.sin_ulps, 3.0);
  EXPECT_LE(worst.cos_ulps, 3.0);
}

TEST(SinCos, ExactAtZeroAndStandardBeyondItsRangeAndForNaN) {
  double s, c;
  sin_cos(0.0, s, c);
  EXPECT_EQ(s, 0.0);
  EXPECT_EQ(c, 1.0);
  for (double x : {1e5 + 1.0, -3e7, 1e300}) {
    sin_cos(x, s, c);
    EXPECT_EQ(s, std::sin(x)) << x;
    EXPECT_EQ(c, std::cos(x)) << x;
  }
  sin_cos(std::numeric_limits<double>::quiet_NaN(), s, c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
}

// The four-lane version forward_kinematics uses gives sin_cos's bits, in
// every quadrant, at the multiples of π/4 where the quadrant changes, for
// negative angles and when one lane is beyond the range (all four fall back).
TEST(SinCos, FourAtOnceGivesTheBitsOfOneAtATime) {
  std::mt19937_64 gen(5);
  std::uniform_real_distribution<double> joint(-20.0, 20.0), far(-1e5, 1e5);
  std::vector<double> angles;
  for (int k = -64; k <= 64; ++k)
    for (double d : {0.0, 1e-15, -1e-15, 1e-8, -1e-8}) angles.push_back(k * (M_PI / 4) + d);
  for (int i = 0; i < 100000; ++i) angles.push_back(i % 2 ? joint(gen) : far(gen));
  angles.insert(angles.end(), {0.0, -0.0, 2e5, std::numeric_limits<double>::quiet_NaN(), 1.0, -1.0, 3.0, -3.0});
  while (angles.size() % 4 != 0) angles.push_back(0.5);
  int compared = 0;
  for (std::size_t i = 0; i < angles.size(); i += 4) {
    double s4[4], c4[4];
    sin_cos_4(&angles[i], s4, c4);
    for (int l = 0; l < 4; ++l) {
      double s, c;
      sin_cos(angles[i + l], s, c);
      EXPECT_EQ(std::memcmp(&s, &s4[l], sizeof s), 0) << angles[i + l];
      EXPECT_EQ(std::memcmp(&c, &c4[l], sizeof c), 0) << angles[i + l];
      ++compared;
    }
  }
  EXPECT_GT(compared, 100000);
}

}  // namespace
}  // namespace safeprio::engine
