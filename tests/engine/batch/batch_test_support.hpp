// Candidates for the batch tests: priority parameters drawn uniformly in a box.
#pragma once

#include "safeprio/optimize/random.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace safeprio::engine::testing {

/// `count` points of [lower, upper]^n, drawn coordinate by coordinate from Rng(seed).
inline std::vector<Eigen::VectorXd> random_candidates(int count, int n, double lower, double upper,
                                                      std::uint64_t seed) {
  optimize::Rng rng(seed);
  std::vector<Eigen::VectorXd> out;
  for (int i = 0; i < count; ++i) {
    Eigen::VectorXd x(n);
    for (int k = 0; k < n; ++k) x(k) = lower + (upper - lower) * rng.uniform();
    out.push_back(x);
  }
  return out;
}

}  // namespace safeprio::engine::testing
