// Per-term strides and tracking terms over several tasks (docs/SCENARIOS.md,
// "Fitness"): φ recomputed by hand from a recorded rollout.
#include "safeprio/engine/rollout/rollout.hpp"

#include "engine/scenario_support.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace safeprio::engine {
namespace {

using testing::parse_text;

// RB1 shortened to 2 s, with the fitness block replaced by `fitness`.
Scenario rb1_with(const std::string& fitness) {
  std::string text = testing::short_rb("rb1", "2");
  const auto from = text.find("fitness:");
  const auto to = text.find("episode:");
  text.replace(from, to - from, fitness);
  return parse_text(text);
}

struct Sums {
  double both = 0.0;    // Σ_k (‖e_ee‖ + ‖e_elbow‖) over k % stride == 0
  double effort = 0.0;  // Σ_k ‖u‖² over k % effort_stride == 0
};

// The recorded series has one row every 10 steps (row r = step 10 r).
Sums hand_sums(const TimeSeries& series, int stride, int effort_stride) {
  Sums s;
  for (std::size_t row = 0; row < series.rows(); ++row) {
    const std::size_t step = 10 * row;
    if (step % static_cast<std::size_t>(stride) == 0)
      s.both += series.at(row, series.column("err_end_effector")) + series.at(row, series.column("err_elbow"));
    if (step % static_cast<std::size_t>(effort_stride) == 0)
      for (int j = 1; j <= 7; ++j) s.effort += std::pow(series.at(row, series.column("u_joint_" + std::to_string(j))), 2);
  }
  return s;
}

TEST(FitnessTerms, TwoTaskTrackingTermWithItsOwnStrideMatchesTheHandSum) {
  const Scenario s = rb1_with(R"(fitness:
  stride: 10
  terms:
    - {type: tracking, tasks: [end_effector, elbow], norm: l2, stride: 100, weight: 0.5, scale: 120}
    - {type: effort, stride: 50, weight: 0.5, scale: 3.5e5}
)");
  ASSERT_EQ(s.fitness.terms[0].stride, 100);
  ASSERT_EQ(s.fitness.terms[1].stride, 50);
  const ScenarioModel model(s);
  Rollout rollout(model);
  const Eigen::VectorXd start = s.optimizer.start;
  const RolloutResult r = rollout.run(start, {false, 10});
  ASSERT_TRUE(r.status.empty()) << r.status;
  ASSERT_EQ(r.series.rows(), 200u);
  const Sums h = hand_sums(r.series, 100, 50);
  const double phi = -(0.5 * h.both / 120 + 0.5 * h.effort / 3.5e5);
  EXPECT_NEAR(r.fitness, phi, 1e-12 * std::abs(phi));

  // The same rollout with the file-wide stride (10) sums ten times as many
  // samples: φ changes exactly as the hand sums say.
  const Scenario dense = rb1_with(R"(fitness:
  stride: 10
  terms:
    - {type: tracking, tasks: [end_effector, elbow], norm: l2, weight: 0.5, scale: 120}
    - {type: effort, weight: 0.5, scale: 3.5e5}
)");
  const ScenarioModel dense_model(dense);
  Rollout dense_rollout(dense_model);
  const RolloutResult d = dense_rollout.run(start);
  const Sums hd = hand_sums(r.series, 10, 10);
  const double phi_dense = -(0.5 * hd.both / 120 + 0.5 * hd.effort / 3.5e5);
  EXPECT_NEAR(d.fitness, phi_dense, 1e-12 * std::abs(phi_dense));
  EXPECT_GT(hd.both, 5 * h.both);  // really a different sampling
}

TEST(FitnessTerms, OneClipOnTheSumOfTheTasksErrors) {
  // Hand sums first, unclipped; then a clip between the larger single-task sum
  // and the two-task sum: one term over both tasks is clipped, two separate
  // terms with the same clip are not.
  const Scenario probe = rb1_with(R"(fitness:
  terms:
    - {type: tracking, task: end_effector, norm: l2, stride: 100}
    - {type: tracking, task: elbow, norm: l2, stride: 100}
)");
  const ScenarioModel probe_model(probe);
  Rollout probe_rollout(probe_model);
  const RolloutResult p = probe_rollout.run(probe.optimizer.start, {false, 10});
  double ee = 0.0, elbow = 0.0;
  for (std::size_t row = 0; row < p.series.rows(); row += 10) {
    ee += p.series.at(row, p.series.column("err_end_effector"));
    elbow += p.series.at(row, p.series.column("err_elbow"));
  }
  EXPECT_NEAR(p.fitness, -(ee + elbow), 1e-12 * (ee + elbow));
  const double clip = 0.5 * (std::max(ee, elbow) + ee + elbow);
  const std::string c = std::to_string(clip);

  const Scenario joint = rb1_with("fitness:\n  terms:\n    - {type: tracking, tasks: [end_effector, elbow], norm: l2, "
                                  "stride: 100, clip: " + c + "}\n");
  const ScenarioModel joint_model(joint);
  const double clip_read = joint.fitness.terms[0].clip;
  EXPECT_EQ(Rollout(joint_model).run(joint.optimizer.start).fitness, -clip_read);

  const Scenario separate = rb1_with("fitness:\n  terms:\n    - {type: tracking, task: end_effector, norm: l2, stride: 100, "
                                     "clip: " + c + "}\n    - {type: tracking, task: elbow, norm: l2, stride: 100, clip: " +
                                     c + "}\n");
  const ScenarioModel separate_model(separate);
  const double phi_separate = Rollout(separate_model).run(separate.optimizer.start).fitness;
  EXPECT_NEAR(phi_separate, -(ee + elbow), 1e-12 * (ee + elbow));
}

TEST(FitnessTerms, BadTermsAreRejectedWithTheirKey) {
  auto message = [](const std::string& fitness) {
    try {
      rb1_with(fitness);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("fitness:\n  terms: [{type: tracking, task: elbow, tasks: [elbow]}]\n").find("either task"),
            std::string::npos);
  EXPECT_NE(message("fitness:\n  terms: [{type: tracking, tasks: [elbow, posture]}]\n")
                .find("fitness.terms[0].tasks[1]: expected the name of a cartesian_position task"),
            std::string::npos);
  EXPECT_NE(message("fitness:\n  terms: [{type: effort, stride: 0}]\n").find("fitness.terms[0].stride"),
            std::string::npos);
  EXPECT_NE(message("fitness:\n  terms: [{type: effort, tasks: [elbow]}]\n").find("takes no task"), std::string::npos);
}

}  // namespace
}  // namespace safeprio::engine
