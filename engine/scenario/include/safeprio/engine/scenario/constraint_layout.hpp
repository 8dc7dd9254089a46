// The constraint vector of a scenario: which constraint sits at which index,
// its name, and its instantaneous value g(t) (≤ 0 satisfied). Names and values
// come from the same block list, so they cannot fall out of step.
//
// Order: q_lower_<joint>..., q_upper_<joint>..., [qd_lower..., qd_upper...,]
// [tau_lower..., tau_upper...,] dist_<check point>__<obstacle>... (check
// points outer, obstacles inner), dist_link_<link>__<obstacle>... (links
// outer), dist_self_<link>__<link>... (self-collision pairs).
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
                   const std::vector<std::string>& check_points, const std::vector<std::string>& obstacles,
                   const std::vector<std::string>& links = {}, const std::vector<double>& link_clearances_m = {},
                   const std::vector<std::string>& self_pairs = {}, double self_clearance_m = 0.0);

  int size() const { return static_cast<int>(names_.size()); }
  const std::vector<std::string>& names() const { return names_; }
  /// Rows × columns of the distance matrix `evaluate` expects ((check
  /// points, then links) × obstacles).
  int distance_rows() const { return distance_rows_; }
  int distance_cols() const { return distance_cols_; }
  /// The clearance of each row of that matrix (m).
  const Eigen::VectorXd& row_clearances_m() const { return row_clearance_m_; }
  int self_pairs() const { return self_pairs_; }
  double self_clearance_m() const { return self_clearance_m_; }
  /// Index of the first distance constraint in the vector.
  int first_distance() const { return first_distance_; }

  /// Writes the size() values g of one sample into `g` (no allocation):
  /// lower − value and value − upper for the bounds, clearance − distance for
  /// every (row, obstacle) pair of `distances_m` and every self pair of
  /// `self_m` (dim self_pairs(); may be null when there are none).
  void evaluate(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Eigen::VectorXd& u,
                const Eigen::MatrixXd& distances_m, double* g, const Eigen::VectorXd* self_m = nullptr) const;

 private:
  struct Bounds {
    Quantity quantity;
    Eigen::VectorXd lower, upper;
  };
  std::vector<Bounds> bounds_;
  int distance_rows_ = 0, distance_cols_ = 0, self_pairs_ = 0, first_distance_ = 0;
  Eigen::VectorXd row_clearance_m_;
  double self_clearance_m_ = 0.0;
  std::vector<std::string> names_;
};

}  // namespace safeprio::engine
