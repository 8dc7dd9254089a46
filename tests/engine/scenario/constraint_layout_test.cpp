// The constraint layout produces names and values from one block list: on a
// hand-made 2-joint case with every block on, each value sits under the name
// that describes it.
#include "safeprio/engine/scenario/constraint_layout.hpp"

#include "safeprio/engine/scenario/scenario.hpp"

#include <gtest/gtest.h>

namespace safeprio::engine {
namespace {

TEST(ConstraintLayout, NamesAndValuesAgreeOnAHandMadeCase) {
  ConstraintSpec spec;
  spec.joint_position = spec.joint_velocity = spec.torque = true;
  spec.clearance_m = 0.05;
  const Eigen::Vector2d lower(-1.0, -2.0), upper(1.0, 2.0), velocity(3.0, 4.0), torque(10.0, 20.0);
  const ConstraintLayout layout(spec, {"a", "b"}, lower, upper, velocity, torque, {"tip", "elbow"}, {"wall"});
  const std::vector<std::string> expected_names = {
      "q_lower_a",   "q_lower_b",   "q_upper_a",   "q_upper_b",   "qd_lower_a",          "qd_lower_b",
      "qd_upper_a",  "qd_upper_b",  "tau_lower_a", "tau_lower_b", "tau_upper_a",         "tau_upper_b",
      "dist_tip__wall", "dist_elbow__wall"};
  EXPECT_EQ(layout.names(), expected_names);
  const std::vector<std::string> expected_families = {
      "joint_position", "joint_position", "joint_position", "joint_position", "joint_velocity",
      "joint_velocity", "joint_velocity", "joint_velocity", "torque",         "torque",
      "torque",         "torque",         "distance",       "distance"};
  EXPECT_EQ(layout.families(), expected_families);
  ASSERT_EQ(layout.size(), 14);
  EXPECT_EQ(layout.distance_rows(), 2);
  EXPECT_EQ(layout.distance_cols(), 1);

  const Eigen::Vector2d q(0.5, -2.5), qd(-3.5, 1.0), u(5.0, 25.0);
  Eigen::MatrixXd d(2, 1);
  d << 0.2, 0.01;
  std::vector<double> g(14, 99.0);
  layout.evaluate(q, qd, u, d, g.data());
  const std::vector<double> expected = {-1.5, 0.5,  -0.5, -4.5, 0.5,   -5.0, -6.5,
                                        -3.0, -15.0, -45.0, -5.0, 5.0, -0.15, 0.04};
  for (std::size_t i = 0; i < g.size(); ++i) EXPECT_DOUBLE_EQ(g[i], expected[i]) << layout.names()[i];
}

TEST(ConstraintLayout, BlocksThatAreOffTakeNoRows) {
  ConstraintSpec spec;
  spec.joint_position = false;
  spec.joint_velocity = false;
  spec.torque = true;
  const Eigen::Vector2d zero = Eigen::Vector2d::Zero(), torque(1.0, 2.0);
  const ConstraintLayout layout(spec, {"a", "b"}, zero, zero, zero, torque, {}, {});
  EXPECT_EQ(layout.names(), (std::vector<std::string>{"tau_lower_a", "tau_lower_b", "tau_upper_a", "tau_upper_b"}));
  std::vector<double> g(4);
  layout.evaluate(zero, zero, Eigen::Vector2d(1.5, -3.0), Eigen::MatrixXd(0, 0), g.data());
  EXPECT_EQ(g, (std::vector<double>{-2.5, 1.0, 0.5, -5.0}));
}

}  // namespace
}  // namespace safeprio::engine
