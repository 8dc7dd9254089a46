// The planar convex hull (engine::planar_convex_hull, the support polygon of
// the balance constraint and of the figures) against a brute-force one: the
// corners are the ends of the edges (a, b) that have no point to their right
// and none on their line beyond them, in counter-clockwise order from the
// lowest-x point.
#include "safeprio/engine/model/planar_hull.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace safeprio::engine {
namespace {

double cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
}

// The hull's corners by brute force: the ends of every pair (a, b) with every
// point left of a→b or on the segment's line between a and b (a corner, not a
// point inside an edge), sorted counter-clockwise about their centroid from
// the lowest-x (then lowest-y) one.
std::vector<Eigen::Vector2d> brute_force_hull(const std::vector<Eigen::Vector2d>& points) {
  std::vector<Eigen::Vector2d> corners;
  auto add = [&](const Eigen::Vector2d& p) {
    if (std::none_of(corners.begin(), corners.end(), [&](const Eigen::Vector2d& c) { return c == p; })) corners.push_back(p);
  };
  for (const auto& a : points)
    for (const auto& b : points) {
      if (a == b) continue;
      bool edge = true;
      for (const auto& c : points) {
        const double side = cross(a, b, c);
        // On the line: must lie between a and b, or a→b is not a hull edge's full length.
        const double s = (c - a).dot(b - a) / (b - a).squaredNorm();
        edge = edge && (side > 0.0 || (side == 0.0 && s >= 0.0 && s <= 1.0));
      }
      if (edge) {
        add(a);
        add(b);
      }
    }
  const auto lower = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  };
  if (corners.empty() && !points.empty()) corners.push_back(points.front());  // every point the same
  if (corners.size() < 3) {
    std::sort(corners.begin(), corners.end(), lower);  // a segment from its lower end
    return corners;
  }
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (const auto& c : corners) centre += c / static_cast<double>(corners.size());
  const auto lowest = *std::min_element(corners.begin(), corners.end(), lower);
  const double start = std::atan2(lowest.y() - centre.y(), lowest.x() - centre.x());
  auto turn = [&](const Eigen::Vector2d& c) {
    double a = std::atan2(c.y() - centre.y(), c.x() - centre.x()) - start;
    while (a < 0.0) a += 2.0 * std::acos(-1.0);
    return a;
  };
  std::sort(corners.begin(), corners.end(), [&](const auto& a, const auto& b) { return turn(a) < turn(b); });
  return corners;
}

TEST(PlanarHull, IsTheBruteForceHullOfRandomPointSets) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> count(3, 32);
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<Eigen::Vector2d> points(static_cast<std::size_t>(count(rng)));
    // Some on a grid, so that collinear and repeated points occur.
    for (auto& p : points) p = trial % 3 == 0 ? Eigen::Vector2d(std::round(2 * u(rng)), std::round(2 * u(rng))) : Eigen::Vector2d(u(rng), u(rng));
    const std::vector<Eigen::Vector2d> expected = brute_force_hull(points);
    const std::vector<Eigen::Vector2d> hull = planar_convex_hull(points);
    ASSERT_EQ(hull.size(), expected.size()) << "trial " << trial;
    for (std::size_t i = 0; i < hull.size(); ++i) EXPECT_EQ(hull[i], expected[i]) << "trial " << trial << " corner " << i;
  }
}

TEST(PlanarHull, DegenerateSetsAndTheStackForm) {
  // A square with a point inside, one on an edge and a repeated corner.
  const std::vector<Eigen::Vector2d> square = {{1, 1}, {0, 0}, {0.5, 0.5}, {1, 0}, {0.5, 0}, {0, 1}, {1, 1}};
  const std::vector<Eigen::Vector2d> expected = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  EXPECT_EQ(planar_convex_hull(square), expected);
  // The stack form writes the same corners and says how many.
  Eigen::Vector2d scratch[7], hull[14];
  ASSERT_EQ(planar_convex_hull(square.data(), 7, scratch, hull), 4);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(hull[i], expected[static_cast<std::size_t>(i)]);
  // Collinear points: the segment's two ends; one point, or one repeated: that point.
  const std::vector<Eigen::Vector2d> line = {{2, 2}, {0, 0}, {1, 1}, {3, 3}};
  EXPECT_EQ(planar_convex_hull(line), (std::vector<Eigen::Vector2d>{{0, 0}, {3, 3}}));
  EXPECT_EQ(planar_convex_hull({{1, 2}}), (std::vector<Eigen::Vector2d>{{1, 2}}));
  EXPECT_EQ(planar_convex_hull({{1, 2}, {1, 2}, {1, 2}}), (std::vector<Eigen::Vector2d>{{1, 2}}));
  EXPECT_TRUE(planar_convex_hull(std::vector<Eigen::Vector2d>{}).empty());
}

}  // namespace
}  // namespace safeprio::engine
