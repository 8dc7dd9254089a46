// The balance constraints of a standing robot (constraints.balance,
// docs/ENGINE.md "Balance constraints"): the geometry of the support polygon
// and the per-sample state the constraint values are computed from.
#pragma once

#include "safeprio/engine/model/robot_model.hpp"

#include <Eigen/Core>

namespace safeprio::engine {

/// contacts.feet holds at most this many feet (the support polygon's
/// corners live on the stack: 4 per foot).
inline constexpr int kMostFeet = 8;

/// Signed depth of the point `p` in the convex hull of `points[0 … n)` (x, y):
/// its distance to the nearest edge when inside (> 0), minus its distance
/// to the hull when outside (< 0), 0 on the boundary. A hull of fewer than
/// three non-collinear points is a segment or a point: minus the distance
/// to it. n ≤ 4 kMostFeet; n = 0 gives −infinity. No allocation.
double convex_hull_depth(const Eigen::Vector2d* points, int n, const Eigen::Vector2d& p);

/// One foot at one sample: where its sole is and what the ground did to it.
struct FootSample {
  Pose sole;                  ///< the sole frame in the world (lower-face centre, z into the sole)
  double normal_N = 0.0;      ///< ContactWrench::normal_N
  double tangential_N = 0.0;  ///< ContactWrench::tangential_N
  Eigen::Vector2d cop_m = Eigen::Vector2d::Zero();  ///< CoP in the sole frame
  int points = 0;             ///< contact points that carried an impulse (0: no CoP)
};

/// The state the balance constraints of one sample read.
struct BalanceSample {
  const FootSample* feet = nullptr;  ///< one per contacts.feet, in order
  Eigen::Vector3d com_m = Eigen::Vector3d::Zero();  ///< the robot's centre of mass, world
  double base_height_m = 0.0;        ///< root link origin above the ground
  double min_base_height_m = 0.0;    ///< the threshold in use (constraints.balance)
};

}  // namespace safeprio::engine
