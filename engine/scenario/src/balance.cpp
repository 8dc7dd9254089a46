#include "safeprio/engine/scenario/balance.hpp"

#include "safeprio/engine/model/planar_hull.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace safeprio::engine {
namespace {

double cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

double segment_distance(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p) {
  const Eigen::Vector2d ab = b - a;
  const double length2 = ab.squaredNorm();
  const double s = length2 > 0.0 ? std::clamp((p - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
  return (a + s * ab - p).norm();
}

}  // namespace

double convex_hull_depth(const Eigen::Vector2d* points, int n, const Eigen::Vector2d& p) {
  constexpr int kMost = 4 * kMostFeet;
  if (n <= 0) return -std::numeric_limits<double>::infinity();
  n = std::min(n, kMost);
  std::array<Eigen::Vector2d, kMost> scratch;
  std::array<Eigen::Vector2d, 2 * kMost> hull;
  const int h = planar_convex_hull(points, n, scratch.data(), hull.data());
  if (h < 3) return -(h == 1 ? (hull[0] - p).norm() : segment_distance(hull[0], hull[1], p));
  // Inside: the smallest distance to an edge's line; outside: to the boundary.
  double inside = std::numeric_limits<double>::infinity();
  bool outside = false;
  for (int i = 0; i < h; ++i) {
    const Eigen::Vector2d& a = hull[i];
    const Eigen::Vector2d& b = hull[(i + 1) % h];
    const double signed_line = cross(a, b, p) / (b - a).norm();  // > 0: left of a→b, inside
    if (signed_line < 0.0) outside = true;
    inside = std::min(inside, signed_line);
  }
  if (!outside) return inside;
  double distance = std::numeric_limits<double>::infinity();
  for (int i = 0; i < h; ++i) distance = std::min(distance, segment_distance(hull[i], hull[(i + 1) % h], p));
  return -distance;
}

}  // namespace safeprio::engine
