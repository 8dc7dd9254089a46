#include "safeprio/reports/figure.hpp"

#include "reports/test_images.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace safeprio::reports {
namespace {

using testing::decode;
using testing::near;
using testing::pixel;

FigureOptions size(int w, int h, int rows = 1, int cols = 1) { return FigureOptions::grid(w, h, rows, cols); }

int row_of(const Mapping& m, double y) { return static_cast<int>(std::floor(m.y_px(y))); }
int col_of(const Mapping& m, double x) { return static_cast<int>(std::floor(m.x_px(x))); }

TEST(Figure, ImageHasTheRequestedSizeAndIsNotBlank) {
  Figure fig(size(640, 420));
  fig.at(0, 0).line({0, 1, 2}, {0, 1, 4}, {}).xlabel("x (m)").ylabel("y (m)").title("t");
  const cv::Mat img = decode(fig.png());
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 640);
  EXPECT_EQ(img.rows, 420);
  EXPECT_GT(testing::ink_fraction(img), 0.01);
}

TEST(Figure, HorizontalLineLandsOnTheRowTheMappingComputes) {
  Figure fig(size(700, 450));
  Axes& ax = fig.at(0, 0);
  const Color c = colors::kBlue;
  ax.line({0, 10}, {0.5, 0.5}, {c, 2.0, false, {}}).include_y(0.0).include_y(1.0).xlabel("t (s)").ylabel("v (m)");
  const cv::Mat img = decode(fig.png());
  const Mapping& m = ax.mapping();
  const int row = row_of(m, 0.5);
  ASSERT_TRUE(m.contains_px(m.x_px(5.0), m.y_px(0.5)));
  for (double x : {1.0, 3.3, 5.0, 7.7, 9.0}) {
    EXPECT_LE(testing::distance(pixel(img, col_of(m, x), row), c), 40) << "x = " << x << " row " << row;
    // Well off the line there is no line colour.
    EXPECT_GT(testing::distance(pixel(img, col_of(m, x), row + 8), c), 80);
    EXPECT_GT(testing::distance(pixel(img, col_of(m, x), row - 8), c), 80);
  }
}

TEST(Figure, DiagonalLineFollowsTheMappingOnLinearAndLogAxes) {
  Figure fig(size(900, 450, 1, 2));
  std::vector<double> x, y, ylog;
  for (int i = 0; i <= 50; ++i) {
    x.push_back(i * 0.2);
    y.push_back(i * 0.2);
    ylog.push_back(std::pow(10.0, -6.0 + 0.16 * i));  // 1e-6 … 1e2
  }
  Axes& lin = fig.at(0, 0);
  Axes& log = fig.at(0, 1);
  lin.line(x, y, {colors::kVermillion, 2.0, false, {}});
  log.line(x, ylog, {colors::kBluishGreen, 2.0, false, {}}).yscale(Scale::kLog);
  const cv::Mat img = decode(fig.png());
  for (int i = 5; i <= 45; i += 10) {
    const double xi = i * 0.2;
    EXPECT_TRUE(near(img, col_of(lin.mapping(), xi), row_of(lin.mapping(), xi), colors::kVermillion)) << xi;
    EXPECT_TRUE(near(img, col_of(log.mapping(), xi), row_of(log.mapping(), ylog[static_cast<std::size_t>(i)]),
                     colors::kBluishGreen))
        << xi;
  }
  // Equal ratios are equal distances on a log axis.
  const Mapping& m = log.mapping();
  EXPECT_NEAR(m.y_px(1e-4) - m.y_px(1e-3), m.y_px(1e-1) - m.y_px(1.0), 1e-9);
}

TEST(Figure, TickLabelsCoverTheDataRange) {
  Figure fig(size(600, 400));
  Axes& ax = fig.at(0, 0);
  ax.line({-3.7, 12.2}, {0.013, 0.0871}, {});
  fig.layout();
  const Mapping& m = ax.mapping();
  EXPECT_LE(m.x_ticks.values.front(), -3.7);
  EXPECT_GE(m.x_ticks.values.back(), 12.2);
  EXPECT_LE(m.y_ticks.values.front(), 0.013);
  EXPECT_GE(m.y_ticks.values.back(), 0.0871);
  EXPECT_LE(m.x.lo, -3.7);
  EXPECT_GE(m.x.hi, 12.2);
  EXPECT_EQ(m.y_ticks.labels.size(), m.y_ticks.values.size());
}

TEST(Figure, BoxPlotMedianSitsOnTheComputedRow) {
  Figure fig(size(700, 500));
  Axes& ax = fig.at(0, 0);
  const Color c = colors::kOrange;
  ax.boxplot({{1, 2, 3, 4, 5, 6, 7, 8, 9}, {10, 20, 30}}, {"a", "b"}, {c, colors::kBlue}).ylabel("value (m)");
  const cv::Mat img = decode(fig.png());
  const Mapping& m = ax.mapping();
  const int x = col_of(m, 1.0);
  // Median 5 (black, 3 px); inside the box (q1 = 3, q3 = 7) the light fill; whisker to 1 in the box colour.
  EXPECT_LE(testing::distance(pixel(img, x + 10, row_of(m, 5.0)), colors::kBlack), 40);
  EXPECT_LE(testing::distance(pixel(img, x + 10, row_of(m, 4.0)), lighten(c, 0.6)), 12);
  EXPECT_LE(testing::distance(pixel(img, x + 10, row_of(m, 6.0)), lighten(c, 0.6)), 12);
  EXPECT_TRUE(near(img, x, row_of(m, 2.0), c));
  EXPECT_TRUE(near(img, col_of(m, 2.0) + 10, row_of(m, 20.0), colors::kBlack));
  // Categories label the x axis at 1 and 2.
  ASSERT_EQ(m.x_ticks.labels.size(), 2u);
  EXPECT_EQ(m.x_ticks.labels[1], "b");
}

TEST(Figure, BandIsBlendedWithItsOpacity) {
  Figure fig(size(600, 400));
  Axes& ax = fig.at(0, 0);
  ax.band({0, 10}, {0.2, 0.2}, {0.6, 0.6}, colors::kBlue, 0.25).include_y(0.0).include_y(1.0);
  const cv::Mat img = decode(fig.png());
  const Mapping& m = ax.mapping();
  const Color blended = lighten(colors::kBlue, 0.75);  // 0.25·blue + 0.75·white
  EXPECT_LE(testing::distance(pixel(img, col_of(m, 3.3), row_of(m, 0.33)), blended), 3);
  EXPECT_LE(testing::distance(pixel(img, col_of(m, 3.3), row_of(m, 0.9)), colors::kWhite), 3);
}

TEST(Figure, AutomaticLegendDoesNotCoverTheData) {
  Figure fig(size(700, 450));
  Axes& ax = fig.at(0, 0);
  std::vector<double> x, y;
  for (int i = 0; i <= 40; ++i) {
    x.push_back(6.0 + 0.1 * i);  // the upper-right corner only
    y.push_back(0.8 + 0.005 * i);
  }
  ax.line(x, y, {colors::kVermillion, 2.0, false, "a long legend label"});
  ax.markers({0.0}, {0.0}, {colors::kBlue, Marker::kCircle, 6.0, true, "origin"});
  const cv::Mat img = decode(fig.png());
  const Mapping& m = ax.mapping();
  for (std::size_t i = 0; i < x.size(); i += 4) {
    EXPECT_TRUE(near(img, col_of(m, x[i]), row_of(m, y[i]), colors::kVermillion)) << "sample " << i;
  }
}

TEST(Figure, EqualAspectGivesTheSameUnitsPerPixelOnBothAxes) {
  Figure fig(size(800, 400));
  Axes& ax = fig.at(0, 0);
  ax.line({0, 1}, {0, 3}, {}).equal_aspect();
  fig.layout();
  const Mapping& m = ax.mapping();
  EXPECT_NEAR((m.x.hi - m.x.lo) / m.width_px, (m.y.hi - m.y.lo) / m.height_px, 1e-12);
  EXPECT_LE(m.y.lo, 0.0);
  EXPECT_GE(m.y.hi, 3.0);
}

TEST(Figure, PanelsOfAGridDoNotOverlap) {
  Figure fig(size(1000, 700, 2, 2));
  for (int i = 0; i < 4; ++i) fig.axes(i).line({0, 1}, {0, i + 1.0}, {}).title("panel").xlabel("x (m)").ylabel("y (m)");
  fig.title("grid");
  fig.layout();
  for (int i = 0; i < 4; ++i) {
    const Mapping& a = fig.axes(i).mapping();
    EXPECT_GE(a.left_px, 0);
    EXPECT_LE(a.left_px + a.width_px, 1000);
    EXPECT_LE(a.top_px + a.height_px, 700);
    for (int j = i + 1; j < 4; ++j) {
      const Mapping& b = fig.axes(j).mapping();
      const bool apart = a.left_px + a.width_px <= b.left_px || b.left_px + b.width_px <= a.left_px ||
                         a.top_px + a.height_px <= b.top_px || b.top_px + b.height_px <= a.top_px;
      EXPECT_TRUE(apart) << i << " vs " << j;
    }
  }
  EXPECT_THROW(fig.at(2, 0), std::out_of_range);
}

TEST(Figure, SameCallsGiveTheSameBytes) {
  auto make = [] {
    Figure fig(size(500, 350, 1, 2));
    fig.title("determinism α σ");
    fig.at(0, 0).line({0, 1, 2}, {1, 3, 2}, {colors::kBlue, 2, true, "dashed"}).band({0, 2}, {0, 1}, {1, 2}, colors::kOrange);
    fig.at(0, 1).boxplot({{1, 2, 3, 9}}, {"x"}).yscale(Scale::kLog).message("note");
    return fig.png();
  };
  const auto a = make();
  const auto b = make();
  EXPECT_EQ(a, b);
  EXPECT_GT(a.size(), 1000u);
}

TEST(Figure, MessagePanelSaysWhatIsMissing) {
  Figure fig(size(600, 400));
  fig.at(0, 0).title("nothing").message("best_rollout.csv: missing");
  const cv::Mat img = decode(fig.png());
  EXPECT_GT(testing::count_color(img, colors::kVermillion, 10), 100);  // the message box frame
  EXPECT_GT(testing::ink_fraction(img), 0.005);
}

TEST(Figure, FallsBackToHersheyWithoutTheTrueTypeFont) {
  FigureOptions o = size(500, 300);
  o.font = "/nonexistent/font.ttf";
  Figure fig(o);
  EXPECT_FALSE(fig.truetype_text());
  fig.title("α and σ − fallback").at(0, 0).line({0, 1}, {0, 1}, {}).xlabel("x (m)").ylabel("α (-)");
  const cv::Mat img = decode(fig.png());
  ASSERT_FALSE(img.empty());
  EXPECT_GT(testing::ink_fraction(img), 0.005);
#ifdef SAFEPRIO_TEST_EXPECT_FREETYPE
  EXPECT_TRUE(Figure(size(100, 100)).truetype_text());
#endif
}

TEST(Figure, NonFiniteAndNonPositiveValuesAreSkippedNotDrawn) {
  Figure fig(size(500, 300));
  Axes& ax = fig.at(0, 0);
  ax.line({0, 1, 2, 3}, {1, std::nan(""), -1, 10}, {}).yscale(Scale::kLog);
  fig.layout();
  EXPECT_GT(ax.mapping().y.lo, 0.0);
  EXPECT_GT(fig.png().size(), 0u);
}

}  // namespace
}  // namespace safeprio::reports
