#include "safeprio/engine/scenario/constraint_layout.hpp"

#include "safeprio/engine/scenario/scenario.hpp"

#include <cassert>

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
                                   const std::vector<std::string>& obstacles)
    : clearance_m_(spec.clearance_m) {
  if (spec.joint_position) bounds_.push_back({Quantity::kJointPosition, lower, upper});
  if (spec.joint_velocity) bounds_.push_back({Quantity::kJointVelocity, -velocity, velocity});
  if (spec.torque) bounds_.push_back({Quantity::kTorque, -torque, torque});
  for (const Bounds& b : bounds_) {
    const std::string prefix = names_of(b.quantity).prefix;
    for (const auto& joint : joints) names_.push_back(prefix + "_lower_" + joint);
    for (const auto& joint : joints) names_.push_back(prefix + "_upper_" + joint);
    families_.resize(names_.size(), names_of(b.quantity).family);
  }
  distance_rows_ = static_cast<int>(check_points.size());
  distance_cols_ = static_cast<int>(obstacles.size());
  for (const auto& point : check_points)
    for (const auto& obstacle : obstacles) names_.push_back("dist_" + point + "__" + obstacle);
  families_.resize(names_.size(), "distance");
}

void ConstraintLayout::evaluate(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Eigen::VectorXd& u,
                                const Eigen::MatrixXd& distances_m, double* g) const {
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
    for (Eigen::Index o = 0; o < distances_m.cols(); ++o) g[k++] = clearance_m_ - distances_m(cp, o);
  assert(k == names_.size());
}

}  // namespace safeprio::engine
