// The paper's iCub experiment E1 (docs/PAPER.md §6) on the real iCub
// description (../shared/real-models/icub; skipped when absent), written
// twice: once with robot.world_frame: l_sole and the paper's coordinates as
// printed, once with every coordinate converted by hand into the root frame
// by the rule of docs/PAPER.md §6.5, p_root = (0.007282 − x, −0.070175 − y,
// z − 0.619438). Both must give the same rollout, up to the rounding of the
// six-decimal offsets of that rule.
#include "safeprio/engine/rollout/rollout.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <filesystem>
#include <numbers>

#include "common/icub_e1.hpp"
#include "engine/engine_test_support.hpp"

namespace safeprio::engine {
namespace {

TEST(IcubWorldFrame, E1InTheSoleFrameGivesTheRolloutOfTheHandConvertedE1) {
  if (!std::filesystem::exists(test::icub_dir() + "/model.urdf"))
    GTEST_SKIP() << "no iCub model at " << test::icub_dir() << " (../shared/real-models/icub is absent)";
  const ScenarioModel sole(parse_scenario(safeprio::test::icub_e1_text(test::icub_dir(), true), "e1_sole.yaml", "/"));
  const ScenarioModel root(parse_scenario(safeprio::test::icub_e1_text(test::icub_dir(), false), "e1_root.yaml", "/"));
  ASSERT_EQ(sole.constraint_count(), 73);  // docs/PAPER.md §6.3
  // The resolved base is the inverse of the rule: l_sole at q0 sits at
  // (0.007282, -0.070175, -0.619438) in the root frame, turned 180° about z.
  const Pose sole_in_root = sole.robot().base_pose().inverse();
  // The rule's offsets are the exact ones rounded to 1e-6 m: each within half a unit.
  EXPECT_LT((sole_in_root.translation_m - Eigen::Vector3d(0.007282, -0.070175, -0.619438)).cwiseAbs().maxCoeff(), 5e-7);
  EXPECT_LT((sole_in_root.rotation - Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ()).toRotationMatrix())
                .norm(), 1e-9);

  Rollout a(sole), b(root);
  RolloutOptions options;
  options.record_stride = 100;
  const Eigen::VectorXd params = sole.scenario().optimizer.start;
  const RolloutResult x = a.run(params, options), y = b.run(params, options);
  ASSERT_FALSE(x.diverged) << x.status;
  ASSERT_EQ(x.steps, y.steps);
  ASSERT_EQ(x.series.rows(), y.series.rows());
  const std::size_t q0 = x.series.column("q_torso_pitch");
  double worst_q = 0.0;
  for (std::size_t r = 0; r < x.series.rows(); ++r)
    for (std::size_t j = 0; j < 17; ++j)
      worst_q = std::max(worst_q, std::abs(x.series.at(r, q0 + j) - y.series.at(r, q0 + j)));
  // Targets and wall differ by at most 0.5e-6 m per axis between the two
  // files; over 20 s that moves the joints by a few 1e-6 rad (measured
  // 2.6e-6), and φ and the summed violations by a few parts in 1e6.
  EXPECT_LT(worst_q, 1e-5) << "rad";
  EXPECT_NEAR(x.fitness, y.fitness, 1e-5 * std::abs(y.fitness));
  ASSERT_EQ(x.constraints.size(), y.constraints.size());
  for (std::size_t i = 0; i < x.constraints.size(); ++i)
    EXPECT_NEAR(x.constraints[i], y.constraints[i], 1e-4 * (1 + std::abs(y.constraints[i]))) << sole.constraint_names()[i];
  std::cout << "E1 sole-frame vs hand-converted: max |dq| = " << worst_q << " rad, phi = " << x.fitness << " vs "
            << y.fitness << "\n";
}

}  // namespace
}  // namespace safeprio::engine
