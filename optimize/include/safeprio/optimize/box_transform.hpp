// Maps an unbounded search space onto a box, coordinate by coordinate, with a
// periodic piecewise linear-quadratic function (the boundary handling used by
// Hansen's pycma): the identity on [l + a_l, u − a_u], a parabola of slope 1 to
// 0 on the a-wide margins inside each bound, and mirrored beyond, so that
// every real number maps into [l, u], the map is C¹, and the bounds themselves
// are attained (at l − a_l and u + a_u). Margins a = min((u − l)/2, (1 + |bound|)/20).
#pragma once

#include "safeprio/optimize/problem.hpp"

namespace safeprio::optimize {

class BoxTransform {
 public:
  explicit BoxTransform(const Bounds& bounds);

  /// Image of `genotype` in the box, written to `out` (same size; may alias).
  void to_box(const Eigen::Ref<const Eigen::VectorXd>& genotype, Eigen::Ref<Eigen::VectorXd> out) const;
  Eigen::VectorXd to_box(const Eigen::VectorXd& genotype) const;
  /// A preimage of x (x in the box): the one in [l − a_l, u + a_u]; identity in the interior.
  Eigen::VectorXd from_box(const Eigen::VectorXd& x) const;

 private:
  Eigen::VectorXd lower_, upper_, margin_lower_, margin_upper_;
};

}  // namespace safeprio::optimize
