// Evaluation capacity in other processes (mpi_cluster.hpp).
#pragma once

#include "safeprio/engine/batch/candidate_queue.hpp"

namespace safeprio::engine {

/// Evaluation slots in other processes. A remote evaluation must equal
/// problem.evaluate(x, mode) bit for bit, which holds when the other side
/// evaluates the same scenario with the same build.
class RemoteEvaluator {
 public:
  virtual ~RemoteEvaluator() = default;
  /// Evaluations that can run at once on the remote side.
  virtual int concurrency() const = 0;
  /// The queue the remote side takes candidates from.
  virtual CandidateQueue& queue() const = 0;
};

}  // namespace safeprio::engine
