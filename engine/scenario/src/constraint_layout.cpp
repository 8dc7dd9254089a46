#include "safeprio/engine/scenario/constraint_layout.hpp"

#include "safeprio/engine/scenario/scenario.hpp"

#include <cassert>

namespace safeprio::engine {
namespace {

const char* prefix_of(ConstraintLayout::Quantity q) {
  switch (q) {
    case ConstraintLayout::Quantity::kJointPosition: return "q";
    case ConstraintLayout::Quantity::kJointVelocity: return "qd";
    case ConstraintLayout::Quantity::kTorque: return "tau";
  }
  return "?";
}

}  // namespace

ConstraintLayout::ConstraintLayout(const ConstraintSpec& spec, const std::vector<std::string>& joints,
                                   const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                                   const Eigen::VectorXd& velocity, const Eigen::VectorXd& torque,
                                   const std::vector<std::string>& check_points,
                                   const std::vector<std::string>& obstacles,
                                   const std::vector<std::string>& links,
                                   const std::vector<double>& link_clearances_m,
                                   const std::vector<std::string>& self_pairs, double self_clearance_m)
    : self_pairs_(static_cast<int>(self_pairs.size())), self_clearance_m_(self_clearance_m) {
  assert(links.size() == link_clearances_m.size());
  if (spec.joint_position) bounds_.push_back({Quantity::kJointPosition, lower, upper});
  if (spec.joint_velocity) bounds_.push_back({Quantity::kJointVelocity, -velocity, velocity});
  if (spec.torque) bounds_.push_back({Quantity::kTorque, -torque, torque});
  for (const Bounds& b : bounds_) {
    const std::string prefix = prefix_of(b.quantity);
    for (const auto& joint : joints) names_.push_back(prefix + "_lower_" + joint);
    for (const auto& joint : joints) names_.push_back(prefix + "_upper_" + joint);
  }
  first_distance_ = static_cast<int>(names_.size());
  distance_rows_ = static_cast<int>(check_points.size() + links.size());
  distance_cols_ = static_cast<int>(obstacles.size());
  row_clearance_m_.resize(distance_rows_);
  for (std::size_t i = 0; i < check_points.size(); ++i) {
    row_clearance_m_(static_cast<Eigen::Index>(i)) = spec.clearance_m;
    for (const auto& obstacle : obstacles) names_.push_back("dist_" + check_points[i] + "__" + obstacle);
  }
  for (std::size_t i = 0; i < links.size(); ++i) {
    row_clearance_m_(static_cast<Eigen::Index>(check_points.size() + i)) = link_clearances_m[i];
    for (const auto& obstacle : obstacles) names_.push_back("dist_link_" + links[i] + "__" + obstacle);
  }
  for (const auto& pair : self_pairs) names_.push_back("dist_self_" + pair);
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
