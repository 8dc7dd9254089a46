#include "safeprio/reports/figure.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace safeprio::reports {
namespace {

TEST(BoxStats, TukeyWhiskersAndOutliersByHand) {
  // Sorted: 1 2 3 4 5 6 7 8 100. Type-7 quartiles: q1 = 3, median = 5, q3 = 7;
  // IQR 4, fences −3 and 13: 100 is an outlier, whiskers end at 1 and 8.
  const BoxStats s = box_stats({5, 3, 100, 1, 8, 2, 7, 4, 6});
  EXPECT_DOUBLE_EQ(s.q1, 3.0);
  EXPECT_DOUBLE_EQ(s.median, 5.0);
  EXPECT_DOUBLE_EQ(s.q3, 7.0);
  EXPECT_DOUBLE_EQ(s.whisker_lo, 1.0);
  EXPECT_DOUBLE_EQ(s.whisker_hi, 8.0);
  ASSERT_EQ(s.outliers.size(), 1u);
  EXPECT_DOUBLE_EQ(s.outliers[0], 100.0);
  EXPECT_EQ(s.n, 9u);
}

TEST(BoxStats, IgnoresNonFiniteValuesAndHandlesEmptyInput) {
  const BoxStats s = box_stats({std::nan(""), 2.0, INFINITY, 4.0});
  EXPECT_EQ(s.n, 2u);
  EXPECT_DOUBLE_EQ(s.median, 3.0);
  EXPECT_DOUBLE_EQ(s.q1, 2.5);  // 2 + 0.25·(4 − 2)
  const BoxStats e = box_stats({});
  EXPECT_EQ(e.n, 0u);
  EXPECT_TRUE(std::isnan(e.median));
}

TEST(Quantile, InterpolatesBetweenOrderStatisticsAndKeepsInfinities) {
  EXPECT_DOUBLE_EQ(quantile_sorted({0, 10}, 0.3), 3.0);
  EXPECT_DOUBLE_EQ(quantile_sorted({1, 2, 3, 4}, 0.5), 2.5);
  EXPECT_TRUE(std::isnan(quantile_sorted({}, 0.5)));
  // A worst-case stand-in must stay infinite, never become NaN (0·inf).
  EXPECT_EQ(quantile_sorted({1, INFINITY, INFINITY}, 0.5), INFINITY);
  EXPECT_DOUBLE_EQ(quantile_sorted({1, 2, INFINITY}, 0.5), 2.0);
}

TEST(Axes, RejectsMismatchedSeriesAndEmptyLimits) {
  Axes ax;
  EXPECT_THROW(ax.line({1, 2}, {1}, {}), std::invalid_argument);
  EXPECT_THROW(ax.band({1, 2}, {1, 2}, {1}, colors::kBlue), std::invalid_argument);
  EXPECT_THROW(ax.xlim(1, 1), std::invalid_argument);
  EXPECT_THROW(ax.boxplot({{1.0}}, {}), std::invalid_argument);
}

}  // namespace
}  // namespace safeprio::reports
