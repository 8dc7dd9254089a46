// Speed work on the control step must not change a single bit of a rollout.
// Two E2 rollouts (the baseline's optimized priorities, and every task at
// α = 0.5 as in tests/bench/icub_bench.cpp) are compared with values this
// build produced before the step was made faster: the fitness exactly, and
// a 64-bit FNV-1a digest of the bytes of every constraint value and of the
// recorded time series (q, q̇, u, α, errors, distances, positions every 50th
// step). They hold for GCC 12 on x86-64 without FMA contraction, the
// project's Release flags; elsewhere the arithmetic may round differently
// and the test is skipped. A change that alters results on purpose must
// re-record them (the printed lines) and say so in its commit.
#include "safeprio/engine/rollout/rollout.hpp"

#include "engine/scenario_support.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>

namespace safeprio::engine {
namespace {

std::uint64_t fnv1a(const std::vector<double>& values) {
  std::uint64_t h = 1469598103934665603ULL;
  for (double v : values) {
    unsigned char bytes[sizeof v];
    std::memcpy(bytes, &v, sizeof v);
    for (unsigned char b : bytes) h = (h ^ b) * 1099511628211ULL;
  }
  return h;
}

struct Digest {
  double fitness;
  int steps;
  std::uint64_t constraints, series;
};

Digest digest(const RolloutResult& r, const char* what) {
  const Digest d{r.fitness, r.steps, fnv1a(r.constraints), fnv1a(r.series.values)};
  std::printf("%s: fitness %a, steps %d, constraints %016" PRIx64 ", series %016" PRIx64 "\n", what, d.fitness,
              d.steps, d.constraints, d.series);
  return d;
}

// The same worker run again: nothing carries over between rollouts.
void expect_same_rollout(const Digest& again, const Digest& first) {
  EXPECT_EQ(again.fitness, first.fitness);
  EXPECT_EQ(again.steps, first.steps);
  EXPECT_EQ(again.constraints, first.constraints);
  EXPECT_EQ(again.series, first.series);
}

// A digest against the values this build recorded (the printed line).
void expect_recorded(const Digest& d, double fitness, std::uint64_t constraints, std::uint64_t series) {
  EXPECT_EQ(d.fitness, fitness);
  EXPECT_EQ(d.constraints, constraints);
  EXPECT_EQ(d.series, series);
}

bool reference_platform() {
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ == 12 && defined(__x86_64__) && !defined(__FMA__) && \
    defined(NDEBUG)
  return true;
#else
  return false;
#endif
}

TEST(IcubBitwise, E2RolloutsAreTheRecordedOnes) {
  const ScenarioModel model(load_scenario(testing::scenario_path("icub_e2")));
  std::ifstream in(SAFEPRIO_SOURCE_DIR "/assets/baselines/icub_e2.json");
  ASSERT_TRUE(in) << "assets/baselines/icub_e2.json";
  const auto baseline = nlohmann::json::parse(in);
  Eigen::VectorXd params(25);
  for (int i = 0; i < 25; ++i) params[i] = baseline.at("solution").at("params").at(static_cast<std::size_t>(i));

  Rollout rollout(model);
  RolloutOptions record;
  record.record_stride = 50;
  const Digest optimized = digest(rollout.run(params, record), "baseline params");
  const Digest fixed = digest(rollout.run_fixed_alpha(Eigen::VectorXd::Constant(5, 0.5), record), "alpha 0.5");
  expect_same_rollout(digest(rollout.run(params, record), "baseline params again"), optimized);
  EXPECT_EQ(optimized.steps, 20000);
  EXPECT_EQ(fixed.steps, 20000);
  if (!reference_platform()) GTEST_SKIP() << "recorded with GCC 12, x86-64, no FMA, Release";
  // Both feasible: every integral constraint is exactly 0 (the same digest);
  // the distances and joint values are in the series. Re-recorded on
  // 2026-12-21 when the step got faster by changing its arithmetic (the
  // normal-equations pseudo-inverse, Rodrigues kinematics, the sin_cos of
  // the joint angles, body-frame Newton–Euler): both fitnesses moved by one
  // unit in the last place. Re-recorded again when the three-row
  // pseudo-inverse took the adjugate of X Xᵀ instead of its L D Lᵀ factors:
  // the optimized fitness moved by two units in the last place, the other
  // not at all. Re-recorded on 2026-12-24 when forward kinematics, Newton–
  // Euler and point kinematics moved to four-lane vectors (every sum of
  // three products now (p0 + p1) + p2 in all three rows, where Eigen's
  // 3 × 3 products summed the third row as p0 + (p1 + p2)): the optimized
  // fitness kept its bits, the α = 0.5 one moved by one unit in the last
  // place; every baseline replays within 1.5e-14 of its stored fitness.
  expect_recorded(optimized, -0x1.9026875bcfce2p-3, 0x4080ad07535cbe63ULL, 0xa80e341d02cf8e77ULL);
  expect_recorded(fixed, -0x1.a70476bb0d0f6p-3, 0x4080ad07535cbe63ULL, 0x2249841da060c41eULL);
}

// The RB1 arm (the fixed-base LWR the speed target is set on): the start
// rollout (only the elbow task on) and every task at α = 0.5, as
// tests/bench/rollout_bench.cpp runs them.
TEST(Rb1Bitwise, StartAndAllTaskRolloutsAreTheRecordedOnes) {
  const ScenarioModel model(load_scenario(testing::scenario_path("rb1")));
  Rollout rollout(model);
  RolloutOptions record;
  record.record_stride = 50;
  const Digest start = digest(rollout.run(model.scenario().optimizer.start, record), "rb1 start");
  const Digest all = digest(rollout.run_fixed_alpha(Eigen::VectorXd::Constant(3, 0.5), record), "rb1 alpha 0.5");
  expect_same_rollout(digest(rollout.run(model.scenario().optimizer.start, record), "rb1 start again"), start);
  EXPECT_EQ(start.steps, 20000);
  EXPECT_EQ(all.steps, 20000);
  if (!reference_platform()) GTEST_SKIP() << "recorded with GCC 12, x86-64, no FMA, Release";
  // Recorded on main a32ce6c (start −0x1.0cad643f97febp-2, α = 0.5
  // −0x1.ed5d9ea0436b5p-3), re-recorded the same day for the four-lane
  // kinematics (see the E2 test): the start fitness moved by 29 units in the
  // last place (1.6e-15), the α = 0.5 one by one; the α = 0.5 rollout
  // violates a constraint, so its constraint digest changed too.
  expect_recorded(start, -0x1.0cad643f97fcep-2, 0xdce53c1df8560f83ULL, 0xfbcef8f60bf3d172ULL);
  expect_recorded(all, -0x1.ed5d9ea0436b4p-3, 0xcedd50d513289a8fULL, 0xa59447ec1b4e8d6fULL);
}

}  // namespace
}  // namespace safeprio::engine
