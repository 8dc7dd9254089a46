// sin_cos against glibc's sin and cos (within 1 ulp of the exact values):
// the largest difference, in units in the last place of glibc's result,
// over a dense grid of joint angles, the neighbourhoods of the multiples of
// π/2 where the argument reduction cancels, and the far range up to 10⁵.
#include "safeprio/engine/model/sin_cos.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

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

}  // namespace
}  // namespace safeprio::engine
