// Deterministic random numbers for the optimizers.
//
// Every draw is reproducible from (run seed, repetition, generation, candidate):
// a run seed is derived per repetition, and each candidate of each generation
// gets its own generator seeded from a fixed mixing function of those numbers.
// So a candidate's sample depends neither on thread scheduling nor on how many
// other candidates were drawn before it, and a checkpoint needs no RNG state.
//
// The standard normal sampler is our own (Marsaglia's polar method on a
// xoshiro256** stream) so results do not depend on the standard library's
// distribution implementation.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>

namespace safeprio::optimize {

/// SplitMix64 output function: a bijective 64-bit mixer (Steele, Lea, Flood 2014).
/// `state` advances by the golden-ratio increment; the return value is the mixed output.
std::uint64_t splitmix64_next(std::uint64_t& state);

/// Seed of repetition `repetition` of a run started with `seed`.
std::uint64_t repetition_seed(std::uint64_t seed, std::uint64_t repetition);
/// Seed of candidate `candidate` of generation `generation` of a run with `run_seed`.
std::uint64_t candidate_seed(std::uint64_t run_seed, std::uint64_t generation, std::uint64_t candidate);
/// candidate_seed(repetition_seed(seed, repetition), generation, candidate).
std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t repetition, std::uint64_t generation,
                       std::uint64_t candidate);

/// xoshiro256** (Blackman & Vigna 2018), state filled from SplitMix64 of the seed.
class Rng {
 public:
  explicit Rng(std::uint64_t seed);

  std::uint64_t next_u64();
  /// Uniform on [0, 1) with 53 random bits.
  double uniform();
  /// Standard normal N(0, 1) (Marsaglia polar method; the second value of each pair is kept).
  double normal();
  /// Fills `out` with independent standard normals.
  void fill_normal(Eigen::Ref<Eigen::VectorXd> out);

 private:
  std::array<std::uint64_t, 4> s_{};
  double spare_normal_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace safeprio::optimize
