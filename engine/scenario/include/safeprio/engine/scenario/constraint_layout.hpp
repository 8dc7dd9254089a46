// The constraint vector of a scenario: which constraint sits at which index,
// its name, and its instantaneous value g(t) (≤ 0 satisfied). Names and values
// come from the same block list, so they cannot fall out of step.
//
// Order: q_lower_<joint>..., q_upper_<joint>..., [qd_lower..., qd_upper...,]
// [tau_lower..., tau_upper...,] dist_<check point>__<obstacle>... (check
// points outer, obstacles inner).
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

namespace safeprio::engine {

struct ConstraintSpec;

class ConstraintLayout {
 public:
  /// What a bound block constrains, read from the state of one sample.
  enum class Quantity { kJointPosition, kJointVelocity, kTorque };

  /// `lower`/`upper`/`velocity`/`torque` are the limits actually used (dim
  /// joints); `check_points` the unique check-point labels.
  ConstraintLayout(const ConstraintSpec& spec, const std::vector<std::string>& joints, const Eigen::VectorXd& lower,
                   const Eigen::VectorXd& upper, const Eigen::VectorXd& velocity, const Eigen::VectorXd& torque,
                   const std::vector<std::string>& check_points, const std::vector<std::string>& obstacles);

  int size() const { return static_cast<int>(names_.size()); }
  const std::vector<std::string>& names() const { return names_; }
  /// Per constraint, the family it belongs to: the constraints section's key
  /// that asked for it ("joint_position", "joint_velocity", "torque") or
  /// "distance" (a check point and an obstacle).
  const std::vector<std::string>& families() const { return families_; }
  /// Rows × columns of the distance matrix `evaluate` expects (check points × obstacles).
  int distance_rows() const { return distance_rows_; }
  int distance_cols() const { return distance_cols_; }

  /// Writes the size() values g of one sample into `g` (no allocation):
  /// lower − value and value − upper for the bounds, clearance − distance for
  /// every (check point, obstacle) pair of `distances_m`.
  void evaluate(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Eigen::VectorXd& u,
                const Eigen::MatrixXd& distances_m, double* g) const;

 private:
  struct Bounds {
    Quantity quantity;
    Eigen::VectorXd lower, upper;
  };
  std::vector<Bounds> bounds_;
  int distance_rows_ = 0, distance_cols_ = 0;
  double clearance_m_ = 0.0;
  std::vector<std::string> names_;
  std::vector<std::string> families_;
};

}  // namespace safeprio::engine
