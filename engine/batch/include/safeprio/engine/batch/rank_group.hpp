// The collective operations the ranks of a job agree with (mpi_run.hpp):
// MpiSession over MPI_COMM_WORLD, or any other group that provides them.
#pragma once

#include <cstdint>
#include <vector>

namespace safeprio::engine {

/// Ranks 0 … size()−1; every member calls each collective in the same order.
class RankGroup {
 public:
  virtual ~RankGroup() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  /// Collective: the lowest rank that passed ok = false, or −1.
  virtual int first_failure(bool ok) const = 0;
  /// Collective: rank 0's value on every rank.
  virtual std::uint64_t broadcast(std::uint64_t value) const = 0;
  /// Collective: every rank's value, in rank order, on every rank.
  virtual std::vector<int> all_gather(int value) const = 0;
};

}  // namespace safeprio::engine
