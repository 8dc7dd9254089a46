// m1–m4 and the summary statistics against hand-computed values.
#include "safeprio/optimize/metrics.hpp"

#include "safeprio/optimize/analytic_problems.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace safeprio::optimize {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(SettlingStep, FirstRowFromWhichTheBestStaysInTheBand) {
  // Final value 100, band ±2.5: rows at 110 and 103 are outside, 102.4 inside.
  const std::vector<TracePoint> trace = {
      {10, 200.0, 0.0}, {20, 110.0, 0.0}, {30, 103.0, 0.0}, {40, 102.4, 0.0}, {50, 100.0, 0.0}};
  EXPECT_EQ(settling_step(trace), 40);
  // A wider band (δ = 10 %) admits 110 (|110 − 100| = 10 <= 10).
  EXPECT_EQ(settling_step(trace, 0.10), 20);
}

TEST(SettlingStep, LeavingTheBandResetsIt) {
  // Not monotone (a penalty method's reported best may change sign of trend):
  // 101 is inside, 90 outside, so the run settles only at 60.
  const std::vector<TracePoint> trace = {{10, 101.0, 0.0}, {30, 90.0, 0.0}, {60, 99.0, 0.0}, {90, 100.0, 0.0}};
  EXPECT_EQ(settling_step(trace), 60);
}

TEST(SettlingStep, NegativeFinalValuesUseTheMagnitude) {
  // HB-like: final −30000, band ±750: −29000 is outside, −29300 inside.
  const std::vector<TracePoint> trace = {{5, -20000.0, 0.0}, {9, -29000.0, 0.0}, {14, -29300.0, 0.0},
                                         {20, -30000.0, 0.0}};
  EXPECT_EQ(settling_step(trace), 14);
}

TEST(SettlingStep, NaNRowsNeverQualifyAndEdgeCases) {
  EXPECT_EQ(settling_step({}), 0);
  EXPECT_EQ(settling_step({{7, 3.0, 0.0}}), 7);
  EXPECT_EQ(settling_step({{3, kNaN, 1.0}, {6, 5.0, 0.0}, {9, 5.0, 0.0}}), 6);
  EXPECT_EQ(settling_step({{3, 1.0, 0.0}, {6, kNaN, 1.0}}), 6);
  // Zero final value: the band is empty, only exact equality settles.
  EXPECT_EQ(settling_step({{1, 1e-9, 0.0}, {2, 0.0, 0.0}, {3, 0.0, 0.0}}), 2);
}

TEST(ComputeMetrics, HandComputedOnTr2) {
  const auto p = make_analytic_problem("TR2");  // x* = (1, 1), g = 2 − x1 − x2
  OptimizerResult r;
  r.x_best = Eigen::Vector2d(0.5, 1.0);  // violates g by 0.5
  r.f_best = 1.25;
  const std::vector<TracePoint> trace = {{1, 5000.0, 0.0}, {2, 1.25, 0.5}};
  const RunMetrics m = compute_metrics(*p, r, trace);
  EXPECT_DOUBLE_EQ(m.m1, 0.5);
  EXPECT_DOUBLE_EQ(m.m2, 0.5);
  EXPECT_EQ(m.m3, 2);
  EXPECT_DOUBLE_EQ(m.m4, 1.25);

  r.x_best = Eigen::Vector2d(4.0, 5.0);  // feasible, 5 away from x*
  EXPECT_DOUBLE_EQ(compute_metrics(*p, r, trace).m1, 5.0);
  EXPECT_DOUBLE_EQ(compute_metrics(*p, r, trace).m2, 0.0);
}

TEST(ComputeMetrics, SumsOnlyViolatedConstraints) {
  // HB at the box's lower corner: g = (h1 − 92, −h1, h2 − 110, 90 − h2, h3 − 25, 20 − h3).
  const auto p = make_analytic_problem("HB");
  OptimizerResult r;
  r.x_best = p->bounds().lower;
  const Evaluation e = p->evaluate(r.x_best, EvaluationMode::kFull);
  double expected = 0.0;
  for (double gj : e.g) expected += gj > 0.0 ? gj : 0.0;
  ASSERT_GT(expected, 0.0);
  r.f_best = e.f;
  EXPECT_DOUBLE_EQ(compute_metrics(*p, r, {}).m2, expected);
}

TEST(IsSuccess, RelativeToleranceAndFeasibilityTolerance) {
  EXPECT_TRUE(is_success(24.306209 + 2e-5, 0.0, 24.306209, 0.0));   // 2e-5 <= 1e-6 · 24.3
  EXPECT_FALSE(is_success(24.306209 + 3e-5, 0.0, 24.306209, 0.0));  // 3e-5 >  2.43e-5
  EXPECT_TRUE(is_success(2.0 + 1e-6, 0.0, 2.0, 0.0));             // max(1, |f*|) = 2
  EXPECT_TRUE(is_success(0.5e-6, 0.0, 0.0, 0.0));                  // max(1, 0) = 1
  EXPECT_TRUE(is_success(-30665.5, 0.0, -30665.5, 0.0));
  EXPECT_TRUE(is_success(-30700.0, 0.0, -30665.5, 0.0));           // better than f* counts
  EXPECT_FALSE(is_success(24.306209, 1e-12, 24.306209, 0.0));      // τ = 0: any violation fails
  // The summed violation is compared with τ absolutely, whatever the size of f*.
  EXPECT_TRUE(is_success(-6961.8138, 3e-9, -6961.8138, 1e-8));
  EXPECT_TRUE(is_success(-6961.8138, 1e-8, -6961.8138, 1e-8));     // the bound itself is feasible
  EXPECT_FALSE(is_success(-6961.8138, 1.1e-8, -6961.8138, 1e-8));
  EXPECT_FALSE(is_success(2.0, std::numeric_limits<double>::quiet_NaN(), 2.0, 1e-8));
  EXPECT_FALSE(is_success(std::numeric_limits<double>::quiet_NaN(), 0.0, 2.0, 1e-8));
}

TEST(Quartiles, TypeSevenInterpolation) {
  // Sorted 1 2 3 4: h(0.25) = 0.75 → 1.75; median 2.5; h(0.75) = 2.25 → 3.25.
  const Quartiles q = quartiles({4.0, 1.0, 3.0, 2.0});
  EXPECT_DOUBLE_EQ(q.q1, 1.75);
  EXPECT_DOUBLE_EQ(q.median, 2.5);
  EXPECT_DOUBLE_EQ(q.q3, 3.25);
  const Quartiles odd = quartiles({5.0, kNaN, 1.0, 3.0});  // NaN ignored: 1 3 5
  EXPECT_DOUBLE_EQ(odd.q1, 2.0);
  EXPECT_DOUBLE_EQ(odd.median, 3.0);
  EXPECT_DOUBLE_EQ(odd.q3, 4.0);
  EXPECT_DOUBLE_EQ(quartiles({7.0}).median, 7.0);
  EXPECT_TRUE(std::isnan(quartiles({}).median));
  EXPECT_TRUE(std::isnan(quartiles({kNaN}).q1));
}

}  // namespace
}  // namespace safeprio::optimize
