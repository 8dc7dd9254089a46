// The convex hull of points in the plane (Andrew's monotone chain), for the
// support polygon of a standing robot: the balance constraint (engine/scenario,
// on the stack in a control step) and the figures that draw it (reports/).
#pragma once

#include <Eigen/Core>

#include <vector>

namespace safeprio::engine {

/// Writes the convex hull of `points[0 … n)` to `hull`, counter-clockwise
/// from the lowest-x (then lowest-y) point, collinear and repeated points
/// dropped, and returns its corner count h (h ≤ n; fewer than 3 for points
/// that are all collinear: the two ends of the segment, or the one point).
/// `scratch` holds n points (sorted into it) and `hull` 2n (the chain's
/// working room). No allocation.
int planar_convex_hull(const Eigen::Vector2d* points, int n, Eigen::Vector2d* scratch, Eigen::Vector2d* hull);

/// The same into a vector.
std::vector<Eigen::Vector2d> planar_convex_hull(const std::vector<Eigen::Vector2d>& points);

}  // namespace safeprio::engine
