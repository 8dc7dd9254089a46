#include "safeprio/optimize/random.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace safeprio::optimize {
namespace {

TEST(Random, SplitMix64MatchesTheReferenceSequence) {
  // Published outputs of Vigna's reference splitmix64.c.
  std::uint64_t state = 0;
  EXPECT_EQ(splitmix64_next(state), 0xe220a8397b1dcdafULL);
  state = 1234567;
  EXPECT_EQ(splitmix64_next(state), 6457827717110365317ULL);
  EXPECT_EQ(splitmix64_next(state), 3203168211198807973ULL);
  EXPECT_EQ(splitmix64_next(state), 9817491932198370423ULL);
}

TEST(Random, SameSeedSameStreamDifferentSeedDifferentStream) {
  Rng a(42), b(42), c(43);
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    const std::uint64_t x = a.next_u64();
    EXPECT_EQ(x, b.next_u64());
    differs = differs || x != c.next_u64();
  }
  EXPECT_TRUE(differs);
}

TEST(Random, SeedDerivationSeparatesEveryCoordinate) {
  std::set<std::uint64_t> seen;
  for (std::uint64_t rep = 0; rep < 4; ++rep)
    for (std::uint64_t gen = 0; gen < 50; ++gen)
      for (std::uint64_t cand = 0; cand < 20; ++cand) seen.insert(mix_seed(7, rep, gen, cand));
  EXPECT_EQ(seen.size(), 4u * 50u * 20u);
  EXPECT_NE(mix_seed(7, 0, 1, 0), mix_seed(7, 0, 0, 1)) << "generation and candidate must not commute";
  EXPECT_NE(mix_seed(7, 1, 0, 0), mix_seed(8, 0, 0, 0));
  EXPECT_EQ(mix_seed(7, 2, 3, 4), candidate_seed(repetition_seed(7, 2), 3, 4));
}

TEST(Random, UniformCoversTheUnitIntervalEvenly) {
  Rng rng(1);
  constexpr int kN = 200000;
  int bins[10] = {};
  double sum = 0.0;
  for (int i = 0; i < kN; ++i) {
    const double u = rng.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    ++bins[static_cast<int>(u * 10)];
    sum += u;
  }
  EXPECT_NEAR(sum / kN, 0.5, 0.003);  // σ of the mean ≈ 0.00065
  for (int b : bins) EXPECT_NEAR(b, kN / 10, 600);  // σ ≈ 134 per bin
}

TEST(Random, NormalHasTheStandardMoments) {
  Rng rng(2);
  constexpr int kN = 400000;
  double m1 = 0, m2 = 0, m3 = 0, m4 = 0;
  int beyond_2sigma = 0;
  for (int i = 0; i < kN; ++i) {
    const double z = rng.normal();
    m1 += z;
    m2 += z * z;
    m3 += z * z * z;
    m4 += z * z * z * z;
    beyond_2sigma += std::abs(z) > 2.0;
  }
  EXPECT_NEAR(m1 / kN, 0.0, 0.008);   // σ ≈ 0.0016
  EXPECT_NEAR(m2 / kN, 1.0, 0.012);   // σ ≈ 0.0022
  EXPECT_NEAR(m3 / kN, 0.0, 0.02);    // σ ≈ 0.0039
  EXPECT_NEAR(m4 / kN, 3.0, 0.08);    // σ ≈ 0.015
  EXPECT_NEAR(static_cast<double>(beyond_2sigma) / kN, 0.0455, 0.0017);  // 2·Φ(−2)
}

TEST(Random, FillNormalIsTheSameStreamAsRepeatedNormal) {
  Rng a(9), b(9);
  Eigen::VectorXd z(7);
  a.fill_normal(z);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(z[i], b.normal());
}

}  // namespace
}  // namespace safeprio::optimize
