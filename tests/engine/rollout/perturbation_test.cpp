// The perturbation families: their sample moments match the distributions
// docs/ROBUSTNESS.md documents, draws depend on (seed, index) only, the
// families are independent streams, and a zero-magnitude perturbation
// reproduces the nominal rollout bit for bit.
#include "safeprio/engine/rollout/perturbation.hpp"

#include "safeprio/engine/rollout/rollout.hpp"
#include "safeprio/optimize/random.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "engine/scenario_support.hpp"

namespace safeprio::engine {
namespace {

Scenario robust_rb1(const std::string& robustness) {
  std::string text = testing::short_rb("rb1", "0.3");
  text += "robustness: " + robustness + "\n";
  return testing::parse_text(text);
}

struct Moments {
  double mean = 0.0, variance = 0.0;
  int n = 0;
  void add(double x) {  // Welford
    ++n;
    const double d = x - mean;
    mean += d / n;
    variance += d * (x - mean);
  }
  double var() const { return variance / (n - 1); }
};

// Sample mean within 4 standard errors and sample variance within 4
// standard errors of a uniform distribution on [lo, hi]; 20000 draws.
void expect_uniform(const Moments& m, double lo, double hi) {
  const double mean = 0.5 * (lo + hi), var = (hi - lo) * (hi - lo) / 12.0;
  EXPECT_NEAR(m.mean, mean, 4.0 * std::sqrt(var / m.n));
  // Var of the sample variance: (μ4 − σ⁴)/n with μ4 = 9σ⁴/5 for a uniform.
  EXPECT_NEAR(m.var(), var, 4.0 * std::sqrt((1.8 - 1.0) * var * var / m.n));
}

constexpr int kDraws = 20000;

TEST(Perturbation, SampleMomentsMatchTheDocumentedDistributions) {
  const Scenario s = robust_rb1(
      "{rollouts: 2, mass: 0.1, com: 0.02, damping: [0.1, 0.5], friction: [0, 0.3], q0: 0.05, target: 0.03, "
      "torque_noise: 0.7, delay: 0.3, obstacles: 0.04}");
  const int dof = 7;
  Moments mass, com, damping, friction, q0, target, obstacle, delay, noise;
  for (int k = 0; k < kDraws; ++k) {
    const Perturbation p =
        sample_perturbation(s, dof, perturbation_seed(11, PerturbationDomain::kTraining, static_cast<std::uint64_t>(k)));
    // One coordinate per family and draw keeps the samples independent.
    const int j = k % dof;
    ASSERT_EQ(p.mass_scale.size(), 7u);
    mass.add(p.mass_scale[static_cast<std::size_t>(j)]);
    com.add(p.com_offset_m[static_cast<std::size_t>(j)](k % 3));
    damping.add(p.joint_damping_Nms(j));
    friction.add(p.joint_friction_Nm(j));
    q0.add(p.q0_offset_rad(j));
    ASSERT_EQ(p.target_offset_m.size(), 3u);
    EXPECT_EQ(p.target_offset_m[2], Eigen::Vector3d::Zero());  // the posture task has no Cartesian target
    target.add(p.target_offset_m[static_cast<std::size_t>(k % 2)](k % 3));
    obstacle.add(p.obstacle_offset_m[0](k % 3));
    delay.add(p.delay ? 1.0 : 0.0);
    optimize::Rng rng(p.noise_seed);
    noise.add(p.torque_noise_Nm * rng.normal());
  }
  expect_uniform(mass, 0.9, 1.1);
  expect_uniform(com, -0.02, 0.02);
  expect_uniform(damping, 0.1, 0.5);
  expect_uniform(friction, 0.0, 0.3);
  expect_uniform(q0, -0.05, 0.05);
  expect_uniform(target, -0.03, 0.03);
  expect_uniform(obstacle, -0.04, 0.04);
  // Bernoulli(0.3): mean p, standard error sqrt(p(1 − p)/n).
  EXPECT_NEAR(delay.mean, 0.3, 4.0 * std::sqrt(0.3 * 0.7 / kDraws));
  // N(0, σ²): mean within 4 σ/√n, variance within 4 σ² √(2/n).
  EXPECT_NEAR(noise.mean, 0.0, 4.0 * 0.7 / std::sqrt(kDraws));
  EXPECT_NEAR(noise.var(), 0.49, 4.0 * 0.49 * std::sqrt(2.0 / kDraws));
}

TEST(Perturbation, DrawsDependOnTheStreamSeedOnlyAndFamiliesAreIndependent) {
  const Scenario one = robust_rb1("{rollouts: 2, q0: 0.05}");
  const Scenario both = robust_rb1("{rollouts: 2, q0: 0.05, mass: 0.2}");
  const std::uint64_t seed = perturbation_seed(3, PerturbationDomain::kTraining, 5);
  const Perturbation a = sample_perturbation(one, 7, seed);
  EXPECT_EQ(sample_perturbation(one, 7, seed).q0_offset_rad, a.q0_offset_rad);
  EXPECT_EQ(sample_perturbation(both, 7, seed).q0_offset_rad, a.q0_offset_rad);  // mass on: q0 unchanged
  EXPECT_TRUE(a.mass_scale.empty());
  EXPECT_NE(sample_perturbation(one, 7, perturbation_seed(3, PerturbationDomain::kTraining, 6)).q0_offset_rad,
            a.q0_offset_rad);
  // Training and validation streams never coincide.
  EXPECT_NE(sample_perturbation(one, 7, perturbation_seed(3, PerturbationDomain::kValidation, 5)).q0_offset_rad,
            a.q0_offset_rad);
}

TEST(Perturbation, ZeroMagnitudeDrawsNothing) {
  const Perturbation p = sample_perturbation(robust_rb1("{rollouts: 4}"), 7, 123);
  EXPECT_FALSE(p.changes_plant());
  EXPECT_EQ(p.joint_damping_Nms.size(), 0);
  EXPECT_EQ(p.q0_offset_rad.size(), 0);
  EXPECT_TRUE(p.target_offset_m.empty());
  EXPECT_TRUE(p.obstacle_offset_m.empty());
  EXPECT_EQ(p.torque_noise_Nm, 0.0);
  EXPECT_FALSE(p.delay);
}

TEST(Perturbation, PerturbedPlantScalesMassAndInertiaAndMovesTheCentreOfMass) {
  const ScenarioModel model(robust_rb1("{rollouts: 2}"));
  Perturbation p;
  p.mass_scale.assign(7, 1.25);
  p.com_offset_m.assign(7, Eigen::Vector3d(0.01, 0.0, -0.02));
  const RobotModel plant = perturbed_plant(model.robot(), p);
  for (int i = 0; i < 7; ++i) {
    const MassProperties& a = model.robot().body(i).mass;
    const MassProperties& b = plant.body(i).mass;
    EXPECT_EQ(b.mass_kg, a.mass_kg * 1.25);
    EXPECT_EQ(b.inertia_kgm2, a.inertia_kgm2 * 1.25);
    EXPECT_EQ(b.com_m, a.com_m + Eigen::Vector3d(0.01, 0.0, -0.02));
  }
}

// Zero magnitudes in every family that changes the plant or the actuation —
// unit mass factors, zero COM offsets, zero damping and friction, zero
// offsets — still build the perturbed world, and it replays the nominal
// rollout exactly.
TEST(Perturbation, AZeroMagnitudePerturbationReproducesTheNominalRolloutBitwise) {
  const ScenarioModel model(robust_rb1("{rollouts: 2}"));
  Perturbation zero;
  zero.mass_scale.assign(7, 1.0);
  zero.com_offset_m.assign(7, Eigen::Vector3d::Zero());
  zero.joint_damping_Nms = Eigen::VectorXd::Zero(7);
  zero.joint_friction_Nm = Eigen::VectorXd::Zero(7);
  zero.q0_offset_rad = Eigen::VectorXd::Zero(7);
  zero.target_offset_m.assign(3, Eigen::Vector3d::Zero());
  zero.obstacle_offset_m.assign(1, Eigen::Vector3d::Zero());
  Rollout nominal(model), perturbed(model, zero);
  const Eigen::VectorXd x = model.scenario().optimizer.start;
  const RolloutResult a = nominal.run(x, {false, 1});
  const RolloutResult b = perturbed.run(x, {false, 1});
  EXPECT_EQ(a.fitness, b.fitness);
  EXPECT_EQ(a.constraints, b.constraints);
  EXPECT_EQ(a.series.values, b.series.values);
  // Sanity: a real perturbation changes the rollout.
  Perturbation heavier = zero;
  heavier.mass_scale.assign(7, 1.1);
  Rollout changed(model, heavier);
  EXPECT_NE(changed.run(x).fitness, a.fitness);
}

}  // namespace
}  // namespace safeprio::engine
