#include "safeprio/optimize/random.hpp"

#include <cmath>

namespace safeprio::optimize {
namespace {

constexpr std::uint64_t kGolden = 0x9e3779b97f4a7c15ULL;

std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Hash-combine through the bijective mixer, so (a, b) and (b, a) differ and
// small consecutive inputs land far apart.
std::uint64_t combine(std::uint64_t h, std::uint64_t v) { return mix64(h ^ mix64(v + kGolden)); }

std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

// Domain tags keep the repetition and candidate derivations from colliding.
constexpr std::uint64_t kRepetitionTag = 0x5245504554495449ULL;  // "REPETITI"
constexpr std::uint64_t kCandidateTag = 0x43414e4449444154ULL;   // "CANDIDAT"

}  // namespace

std::uint64_t splitmix64_next(std::uint64_t& state) {
  state += kGolden;
  return mix64(state);
}

std::uint64_t repetition_seed(std::uint64_t seed, std::uint64_t repetition) {
  return combine(combine(mix64(kRepetitionTag), seed), repetition);
}

std::uint64_t candidate_seed(std::uint64_t run_seed, std::uint64_t generation, std::uint64_t candidate) {
  return combine(combine(combine(mix64(kCandidateTag), run_seed), generation), candidate);
}

std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t repetition, std::uint64_t generation,
                       std::uint64_t candidate) {
  return candidate_seed(repetition_seed(seed, repetition), generation, candidate);
}

Rng::Rng(std::uint64_t seed) {
  std::uint64_t sm = seed;
  for (auto& word : s_) word = splitmix64_next(sm);
}

std::uint64_t Rng::next_u64() {
  const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

double Rng::uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }

double Rng::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_normal_;
  }
  double u, v, r2;
  do {
    u = 2.0 * uniform() - 1.0;
    v = 2.0 * uniform() - 1.0;
    r2 = u * u + v * v;
  } while (r2 >= 1.0 || r2 == 0.0);
  const double scale = std::sqrt(-2.0 * std::log(r2) / r2);
  spare_normal_ = v * scale;
  has_spare_ = true;
  return u * scale;
}

void Rng::fill_normal(Eigen::Ref<Eigen::VectorXd> out) {
  for (Eigen::Index i = 0; i < out.size(); ++i) out[i] = normal();
}

}  // namespace safeprio::optimize
