#include "safeprio/engine/model/planar_hull.hpp"

#include <algorithm>

namespace safeprio::engine {
namespace {

double cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

}  // namespace

int planar_convex_hull(const Eigen::Vector2d* points, int n, Eigen::Vector2d* scratch, Eigen::Vector2d* hull) {
  if (n <= 0) return 0;
  std::copy(points, points + n, scratch);
  std::sort(scratch, scratch + n, [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  // The lower chain left to right, then the upper one back; a turn that is
  // not strictly to the left (collinear or repeated points) is dropped.
  int h = 0;
  for (int i = 0; i < n; ++i) {
    while (h >= 2 && cross(hull[h - 2], hull[h - 1], scratch[i]) <= 0.0) --h;
    hull[h++] = scratch[i];
  }
  for (int i = n - 2, lower = h + 1; i >= 0; --i) {
    while (h >= lower && cross(hull[h - 2], hull[h - 1], scratch[i]) <= 0.0) --h;
    hull[h++] = scratch[i];
  }
  if (h > 1) --h;  // the last point repeats the first
  // All points equal: the upper chain ends on the first point again.
  if (h == 2 && hull[0] == hull[1]) h = 1;
  return h;
}

std::vector<Eigen::Vector2d> planar_convex_hull(const std::vector<Eigen::Vector2d>& points) {
  const int n = static_cast<int>(points.size());
  std::vector<Eigen::Vector2d> scratch(points.size()), hull(2 * points.size());
  hull.resize(static_cast<std::size_t>(planar_convex_hull(points.data(), n, scratch.data(), hull.data())));
  return hull;
}

}  // namespace safeprio::engine
