// The balance constraints on hand-computed cases: the support polygon's
// signed depth (two soles side by side; a point inside, outside, on an edge
// and on a corner; a 3-4-5 triangle whose incircle has radius 1), checked
// against a brute-force hull on random points, and the per-foot values g of
// a known wrench, under the names the layout gives them.
#include "safeprio/engine/scenario/balance.hpp"

#include "safeprio/engine/scenario/constraint_layout.hpp"
#include "safeprio/engine/scenario/scenario.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace safeprio::engine {
namespace {

// The lower-face corners of a sole of half lengths (hx, hy) at (x, y) with a yaw.
void add_corners(std::vector<Eigen::Vector2d>& out, double x, double y, double yaw, double hx, double hy) {
  const Eigen::Rotation2Dd turn(yaw);
  for (const double sx : {-1.0, 1.0})
    for (const double sy : {-1.0, 1.0}) out.push_back(Eigen::Vector2d(x, y) + turn * Eigen::Vector2d(sx * hx, sy * hy));
}

double depth(const std::vector<Eigen::Vector2d>& points, double x, double y) {
  return convex_hull_depth(points.data(), static_cast<int>(points.size()), Eigen::Vector2d(x, y));
}

// Two soles 0.2 × 0.1 m, centres at y = ±0.07: the hull is the rectangle
// x ∈ [−0.1, 0.1], y ∈ [−0.12, 0.12].
TEST(Balance, SupportPolygonOfTwoSolesSideBySide) {
  std::vector<Eigen::Vector2d> corners;
  add_corners(corners, 0.0, 0.07, 0.0, 0.1, 0.05);
  add_corners(corners, 0.0, -0.07, 0.0, 0.1, 0.05);
  EXPECT_NEAR(depth(corners, 0.0, 0.0), 0.1, 1e-15);             // nearest edges: x = ±0.1
  EXPECT_NEAR(depth(corners, 0.05, 0.1), 0.02, 1e-15);           // nearest edge: y = 0.12
  EXPECT_NEAR(depth(corners, 0.15, 0.0), -0.05, 1e-15);          // outside, beyond x = 0.1
  EXPECT_NEAR(depth(corners, 0.13, 0.16), -0.05, 1e-15);         // outside a corner: √(0.03² + 0.04²)
  EXPECT_NEAR(depth(corners, 0.1, 0.0), 0.0, 1e-15);             // on an edge
  EXPECT_NEAR(depth(corners, 0.1, 0.12), 0.0, 1e-15);            // on a corner
  EXPECT_NEAR(depth(corners, 0.0, -0.12), 0.0, 1e-15);
  // The gap between the soles belongs to the polygon.
  EXPECT_NEAR(depth(corners, -0.08, 0.0), 0.02, 1e-15);
}

TEST(Balance, TriangleDepthIsTheIncircleRadiusAtTheIncentre) {
  // The 3-4-5 right triangle's incircle: radius (3 + 4 − 5) / 2 = 1 about (1, 1);
  // points inside the hull do not change it.
  const std::vector<Eigen::Vector2d> points = {{0, 0}, {4, 0}, {0, 3}, {1, 1}, {0.5, 0.5}, {2, 0}};
  EXPECT_NEAR(depth(points, 1.0, 1.0), 1.0, 1e-15);
  EXPECT_NEAR(depth(points, 5.0, 0.0), -1.0, 1e-15);
  EXPECT_NEAR(depth(points, -3.0, -4.0), -5.0, 1e-15);
  // Degenerate hulls: a segment and a point.
  const std::vector<Eigen::Vector2d> segment = {{0, 0}, {2, 0}, {1, 0}};
  EXPECT_NEAR(depth(segment, 1.0, 0.5), -0.5, 1e-15);
  EXPECT_NEAR(depth(segment, 1.0, 0.0), 0.0, 1e-15);
  EXPECT_NEAR(depth({{1, 1}}, 4.0, 5.0), -5.0, 1e-15);
  EXPECT_EQ(convex_hull_depth(nullptr, 0, Eigen::Vector2d::Zero()), -std::numeric_limits<double>::infinity());
}

// An independent hull: an edge (a, b) is on it when no point lies to its
// right; inside depth = min over those lines, outside = −min over their segments.
double brute_force_depth(const std::vector<Eigen::Vector2d>& points, const Eigen::Vector2d& p) {
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  double inside = std::numeric_limits<double>::infinity(), outside = inside;
  bool out = false;
  for (const auto& a : points)
    for (const auto& b : points) {
      if ((a - b).norm() == 0.0) continue;
      bool edge = true;
      for (const auto& c : points) edge = edge && cross(a, b, c) >= -1e-12;
      if (!edge) continue;
      const double line = cross(a, b, p) / (b - a).norm();
      out = out || line < 0.0;
      inside = std::min(inside, line);
      const double s = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
      outside = std::min(outside, (a + s * (b - a) - p).norm());
    }
  return out ? -outside : inside;
}

TEST(Balance, DepthAgreesWithABruteForceHullOnRandomSoles) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.3, 0.3), yaw(-0.6, 0.6);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<Eigen::Vector2d> corners;
    add_corners(corners, u(rng), 0.1 + u(rng) / 3, yaw(rng), 0.1, 0.05);
    add_corners(corners, u(rng), -0.1 + u(rng) / 3, yaw(rng), 0.1, 0.05);
    const Eigen::Vector2d p(u(rng), u(rng));
    EXPECT_NEAR(convex_hull_depth(corners.data(), 8, p), brute_force_depth(corners, p), 1e-12) << "trial " << trial;
  }
}

// Two feet, the friction cone on: the values g of a known state.
TEST(Balance, LayoutNamesAndValuesOfAKnownWrench) {
  ConstraintSpec spec;
  spec.joint_position = false;
  spec.torque = false;
  spec.balance.enabled = true;
  spec.balance.cop_margin_m = 0.01;
  spec.balance.min_normal_force_N = 10.0;
  spec.balance.com_margin_m = 0.015;
  ContactSpec contacts;
  contacts.friction = 0.5;
  contacts.feet = {{"right", Eigen::Vector3d(0.2, 0.1, 0.01)}, {"left", Eigen::Vector3d(0.2, 0.1, 0.01)}};
  const Eigen::VectorXd none(0);
  const ConstraintLayout layout(spec, {}, none, none, none, none, {}, {}, {}, {}, {}, 0.0, &contacts);
  const std::vector<std::string> names = {"cop_x:right",  "cop_y:right",         "friction:right", "normal_force:right",
                                          "cop_x:left",   "cop_y:left",          "friction:left",  "normal_force:left",
                                          "com_support",  "base_height"};
  EXPECT_EQ(layout.names(), names);
  EXPECT_EQ(layout.families(), std::vector<std::string>(names.size(), "balance"));
  EXPECT_EQ(layout.first_balance(), 0);
  ASSERT_EQ(layout.balance_count(), 10);

  FootSample feet[2];
  feet[0].sole.translation_m = Eigen::Vector3d(0.0, -0.07, 0.0);
  feet[0].normal_N = 100.0;
  feet[0].tangential_N = 30.0;
  feet[0].cop_m = Eigen::Vector2d(0.05, -0.03);
  feet[0].points = 4;
  feet[1].sole.translation_m = Eigen::Vector3d(0.0, 0.07, 0.0);
  feet[1].normal_N = 4.0;
  feet[1].tangential_N = 2.5;
  feet[1].points = 0;  // no contact point: no CoP
  BalanceSample sample;
  sample.feet = feet;
  sample.com_m = Eigen::Vector3d(0.05, 0.1, 0.55);
  sample.base_height_m = 0.6;
  sample.min_base_height_m = 0.45;
  std::vector<double> g(10, 99.0);
  layout.evaluate_balance(sample, g.data());
  const std::vector<double> expected = {
      0.05 - (0.1 - 0.01),   // |CoP_x| − (h_x − margin)
      0.03 - (0.05 - 0.01),  // |CoP_y| − (h_y − margin)
      30.0 - 0.5 * 100.0,    // f_t − μ f_n
      10.0 - 100.0,          // f_min − f_n
      0.1,                   // no CoP: h_x
      0.05,                  // no CoP: h_y
      2.5 - 0.5 * 4.0,       // outside the cone
      10.0 - 4.0,            // below the minimum
      0.015 - 0.02,          // the CoM 0.02 m inside the edge y = 0.12
      0.45 - 0.6};
  for (std::size_t i = 0; i < g.size(); ++i) EXPECT_NEAR(g[i], expected[i], 1e-15) << names[i];

  // The friction cone off: no friction rows.
  spec.balance.friction_cone = false;
  const ConstraintLayout without(spec, {}, none, none, none, none, {}, {}, {}, {}, {}, 0.0, &contacts);
  EXPECT_EQ(without.balance_count(), 8);
  EXPECT_EQ(without.names()[2], "normal_force:right");
}

}  // namespace
}  // namespace safeprio::engine
