#include "safeprio/optimize/box_transform.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace safeprio::optimize {
namespace {

const Bounds kBox{Eigen::Vector2d(-10.0, 78.0), Eigen::Vector2d(10.0, 102.0)};

double image(const BoxTransform& t, int i, double v) {
  Eigen::Vector2d g = (kBox.lower + kBox.upper) / 2;
  g[i] = v;
  return t.to_box(Eigen::VectorXd(g))[i];
}

TEST(BoxTransform, IdentityInsideMarginsAndAlwaysInTheBox) {
  const BoxTransform t(kBox);
  // Margins: (1 + |bound|)/20 = 0.55 for ±10; 3.95 and 5.15 for 78 and 102.
  for (double v : {-9.45, -3.0, 0.0, 7.5, 9.45}) EXPECT_EQ(image(t, 0, v), v);
  for (double v : {81.95, 90.0, 96.85}) EXPECT_EQ(image(t, 1, v), v);
  for (double v = -200.0; v <= 200.0; v += 0.37) {
    const double x = image(t, 0, v);
    EXPECT_GE(x, -10.0);
    EXPECT_LE(x, 10.0);
  }
}

TEST(BoxTransform, ReachesTheBoundsWithZeroSlopeAndIsContinuous) {
  const BoxTransform t(kBox);
  EXPECT_DOUBLE_EQ(image(t, 0, -10.55), -10.0);
  EXPECT_DOUBLE_EQ(image(t, 0, 10.55), 10.0);
  EXPECT_DOUBLE_EQ(image(t, 1, 78.0 - 3.95), 78.0);
  const double h = 1e-6;
  EXPECT_NEAR((image(t, 0, -10.55 + h) - image(t, 0, -10.55 - h)) / (2 * h), 0.0, 1e-5);
  EXPECT_NEAR((image(t, 0, -9.45 + h) - image(t, 0, -9.45 - h)) / (2 * h), 1.0, 1e-5);
  for (double v = -60.0; v <= 60.0; v += 0.01) EXPECT_NEAR(image(t, 0, v + 1e-9), image(t, 0, v), 1e-8);
}

TEST(BoxTransform, PeriodicMirrorBeyondTheMargins) {
  const BoxTransform t(kBox);
  const double period = 2.0 * (20.0 + 0.55 + 0.55);
  for (double v : {-9.0, -10.2, 3.3, 10.4}) {
    EXPECT_NEAR(image(t, 0, v + period), image(t, 0, v), 1e-12);
    EXPECT_NEAR(image(t, 0, v - 3 * period), image(t, 0, v), 1e-11);
  }
  EXPECT_NEAR(image(t, 0, 10.55 + 2.0), image(t, 0, 10.55 - 2.0), 1e-12);  // mirror at the upper end
}

TEST(BoxTransform, FromBoxIsAPreimage) {
  const BoxTransform t(kBox);
  for (double x : {-10.0, -9.9, -9.45, 0.0, 9.7, 10.0}) {
    Eigen::VectorXd p(2);
    p << x, 80.0;
    const Eigen::VectorXd back = t.to_box(t.from_box(p));
    EXPECT_NEAR(back[0], x, 1e-12);
    EXPECT_NEAR(back[1], 80.0, 1e-12);
  }
}

TEST(BoxTransform, RejectsAnEmptyInterval) {
  EXPECT_THROW(BoxTransform(Bounds{Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0)}), std::invalid_argument);
}

}  // namespace
}  // namespace safeprio::optimize
