#include "safeprio/engine/scenario/constraint_layout.hpp"

#include "safeprio/engine/scenario/scenario.hpp"

#include <array>
#include <cassert>
#include <cmath>

namespace safeprio::engine {
namespace {

// The name prefix and the family (the constraints section's key) of a block.
struct QuantityNames {
  const char* prefix;
  const char* family;
};

QuantityNames names_of(ConstraintLayout::Quantity q) {
  switch (q) {
    case ConstraintLayout::Quantity::kJointPosition: return {"q", "joint_position"};
    case ConstraintLayout::Quantity::kJointVelocity: return {"qd", "joint_velocity"};
    case ConstraintLayout::Quantity::kTorque: return {"tau", "torque"};
  }
  return {"?", "?"};
}

}  // namespace

ConstraintLayout::ConstraintLayout(const ConstraintSpec& spec, const std::vector<std::string>& joints,
                                   const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                                   const Eigen::VectorXd& velocity, const Eigen::VectorXd& torque,
                                   const std::vector<std::string>& check_points,
                                   const std::vector<std::string>& obstacles,
                                   const std::vector<std::string>& links,
                                   const std::vector<double>& link_clearances_m,
                                   const std::vector<std::string>& self_pairs, double self_clearance_m,
                                   const ContactSpec* contacts)
    : self_pairs_(static_cast<int>(self_pairs.size())), self_clearance_m_(self_clearance_m) {
  assert(links.size() == link_clearances_m.size());
  if (spec.joint_position) bounds_.push_back({Quantity::kJointPosition, lower, upper});
  if (spec.joint_velocity) bounds_.push_back({Quantity::kJointVelocity, -velocity, velocity});
  if (spec.torque) bounds_.push_back({Quantity::kTorque, -torque, torque});
  for (const Bounds& b : bounds_) {
    const std::string prefix = names_of(b.quantity).prefix;
    for (const auto& joint : joints) names_.push_back(prefix + "_lower_" + joint);
    for (const auto& joint : joints) names_.push_back(prefix + "_upper_" + joint);
    families_.resize(names_.size(), names_of(b.quantity).family);
  }
  first_distance_ = static_cast<int>(names_.size());
  distance_rows_ = static_cast<int>(check_points.size() + links.size());
  distance_cols_ = static_cast<int>(obstacles.size());
  row_clearance_m_.resize(distance_rows_);
  for (std::size_t i = 0; i < check_points.size(); ++i) {
    row_clearance_m_(static_cast<Eigen::Index>(i)) = spec.clearance_m;
    for (const auto& obstacle : obstacles) names_.push_back("dist_" + check_points[i] + "__" + obstacle);
  }
  families_.resize(names_.size(), "distance");
  for (std::size_t i = 0; i < links.size(); ++i) {
    row_clearance_m_(static_cast<Eigen::Index>(check_points.size() + i)) = link_clearances_m[i];
    for (const auto& obstacle : obstacles) names_.push_back("dist_link_" + links[i] + "__" + obstacle);
  }
  families_.resize(names_.size(), "link_distance");
  for (const auto& pair : self_pairs) names_.push_back("dist_self_" + pair);
  families_.resize(names_.size(), "self_distance");
  first_balance_ = static_cast<int>(names_.size());
  if (!spec.balance.enabled || !contacts) return;
  const BalanceSpec& b = spec.balance;
  friction_ = contacts->friction;
  cop_margin_m_ = b.cop_margin_m;
  friction_cone_ = b.friction_cone;
  min_normal_force_N_ = b.min_normal_force_N;
  com_margin_m_ = b.com_margin_m;
  assert(contacts->feet.size() <= static_cast<std::size_t>(kMostFeet));
  for (const FootSpec& foot : contacts->feet) {
    balance_feet_.push_back({0.5 * foot.size_m.head<2>()});
    names_.push_back("cop_x:" + foot.frame);
    names_.push_back("cop_y:" + foot.frame);
    if (friction_cone_) names_.push_back("friction:" + foot.frame);
    names_.push_back("normal_force:" + foot.frame);
  }
  names_.push_back("com_support");
  names_.push_back("base_height");
  families_.resize(names_.size(), "balance");
}

void ConstraintLayout::evaluate_balance(const BalanceSample& sample, double* g) const {
  if (!has_balance()) return;
  std::size_t k = static_cast<std::size_t>(first_balance_);
  std::array<Eigen::Vector2d, 4 * kMostFeet> corners;
  int n_corners = 0;
  for (std::size_t f = 0; f < balance_feet_.size(); ++f) {
    const FootSample& foot = sample.feet[f];
    const Eigen::Vector2d& h = balance_feet_[f].half_size_m;
    // No contact point: no CoP; violated by the sole's half length.
    for (int axis = 0; axis < 2; ++axis)
      g[k++] = foot.points > 0 ? std::abs(foot.cop_m(axis)) - (h(axis) - cop_margin_m_) : h(axis);
    if (friction_cone_) g[k++] = foot.tangential_N - friction_ * foot.normal_N;
    g[k++] = min_normal_force_N_ - foot.normal_N;
    for (const double x : {-1.0, 1.0})
      for (const double y : {-1.0, 1.0})
        corners[static_cast<std::size_t>(n_corners++)] =
            sample.feet[f].sole.apply(Eigen::Vector3d(x * h.x(), y * h.y(), 0.0)).head<2>();
  }
  g[k++] = com_margin_m_ - convex_hull_depth(corners.data(), n_corners, sample.com_m.head<2>());
  g[k++] = sample.min_base_height_m - sample.base_height_m;
  assert(k == names_.size());
}

void ConstraintLayout::evaluate(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Eigen::VectorXd& u,
                                const Eigen::MatrixXd& distances_m, double* g, const Eigen::VectorXd* self_m) const {
  std::size_t k = 0;
  for (const Bounds& b : bounds_) {
    const Eigen::VectorXd& value = b.quantity == Quantity::kJointPosition   ? q
                                   : b.quantity == Quantity::kJointVelocity ? qd
                                                                            : u;
    for (Eigen::Index j = 0; j < value.size(); ++j) g[k++] = b.lower(j) - value(j);
    for (Eigen::Index j = 0; j < value.size(); ++j) g[k++] = value(j) - b.upper(j);
  }
  assert(distances_m.rows() == distance_rows_ && distances_m.cols() == distance_cols_);
  for (Eigen::Index cp = 0; cp < distances_m.rows(); ++cp)
    for (Eigen::Index o = 0; o < distances_m.cols(); ++o) g[k++] = row_clearance_m_(cp) - distances_m(cp, o);
  assert(self_pairs_ == 0 || (self_m && self_m->size() == self_pairs_));
  for (int p = 0; p < self_pairs_; ++p) g[k++] = self_clearance_m_ - (*self_m)(p);
  assert(k == names_.size());
}

}  // namespace safeprio::engine
