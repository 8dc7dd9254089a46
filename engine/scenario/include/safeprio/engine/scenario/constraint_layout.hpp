// The constraint vector of a scenario: which constraint sits at which index,
// its name, and its instantaneous value g(t) (≤ 0 satisfied). Names and values
// come from the same block list, so they cannot fall out of step.
//
// Order: q_lower_<joint>..., q_upper_<joint>..., [qd_lower..., qd_upper...,]
// [tau_lower..., tau_upper...,] dist_<check point>__<obstacle>... (check
// points outer, obstacles inner), dist_link_<link>__<obstacle>... (links
// outer), dist_self_<link>__<link>... (self-collision pairs), then the
// balance constraints of a floating base: per foot cop_x:<frame>,
// cop_y:<frame>, [friction:<frame>,] normal_force:<frame>, then com_support
// and base_height (docs/ENGINE.md "Balance constraints").
#pragma once

#include "safeprio/engine/scenario/balance.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace safeprio::engine {

struct ConstraintSpec;
struct ContactSpec;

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
                   const std::vector<std::string>& self_pairs = {}, double self_clearance_m = 0.0,
                   const ContactSpec* contacts = nullptr);

  int size() const { return static_cast<int>(names_.size()); }
  const std::vector<std::string>& names() const { return names_; }
  /// Per constraint, the family it belongs to: the constraints section's key
  /// that asked for it ("joint_position", "joint_velocity", "torque"),
  /// "distance" (a check point and an obstacle), "link_distance" (a link's
  /// geometry and an obstacle), "self_distance" (two links of the robot) or
  /// "balance" (constraints.balance: the feet, the CoM and the base).
  const std::vector<std::string>& families() const { return families_; }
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

  /// Index of the first balance constraint and their count (0: none).
  int first_balance() const { return first_balance_; }
  int balance_count() const { return size() - first_balance_; }
  bool has_balance() const { return balance_count() > 0; }

  /// Writes the balance values g[first_balance() … size()) of one sample
  /// (docs/ENGINE.md "Balance constraints"; no allocation): per foot
  /// |CoP_x| − (h_x − cop_margin) and |CoP_y| − (h_y − cop_margin) in m (h:
  /// the sole's half lengths; h_x, h_y when the foot has no contact point),
  /// f_t − μ f_n and f_min − f_n in N; com_margin − depth of the CoM's ground
  /// projection in the support polygon (m) and min_base_height − base
  /// height (m). `sample.feet` holds one entry per foot.
  void evaluate_balance(const BalanceSample& sample, double* g) const;

  /// Writes the values g[0 … first_balance()) of one sample into `g` (no allocation):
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
  int distance_rows_ = 0, distance_cols_ = 0, self_pairs_ = 0, first_distance_ = 0, first_balance_ = 0;
  struct BalanceFoot {
    Eigen::Vector2d half_size_m;  // sole half lengths along x, y
  };
  std::vector<BalanceFoot> balance_feet_;
  double friction_ = 1.0, cop_margin_m_ = 0.0, min_normal_force_N_ = 0.0, com_margin_m_ = 0.0;
  bool friction_cone_ = false;
  Eigen::VectorXd row_clearance_m_;
  double self_clearance_m_ = 0.0;
  std::vector<std::string> names_;
  std::vector<std::string> families_;
};

}  // namespace safeprio::engine
