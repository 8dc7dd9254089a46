// The ranks of an `mpirun … safeprio optimize --mpi` job (docs/MPI.md).
//
// SPMD: every rank loads the scenario itself. Before anything runs, the
// ranks agree (agree_on_experiment): bad input fails on every rank alike and
// the lowest failing rank says why; then every rank must hold rank 0's
// experiment (the same effective scenario and program version), else the
// lowest rank that differs says so. Then rank 0 is the coordinator — it runs
// the experiment with an MpiDispatcher as its remote evaluator and stops the
// workers with its exit status — and every other rank is a worker
// (run_worker_rank).
#pragma once

#include "safeprio/engine/batch/mpi_cluster.hpp"
#include "safeprio/engine/batch/rank_group.hpp"
#include "safeprio/engine/scenario/scenario_model.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace safeprio::engine {

/// What the ranks agreed on before a run.
struct RankAgreement {
  int failed_rank = -1;    ///< the lowest rank that failed a check, −1 when all agree
  std::string error;       ///< why, on failed_rank only (its message to print)
  std::vector<int> slots;  ///< every rank's evaluation threads, in rank order (when all agree)

  bool agreed() const { return failed_rank < 0; }
};

/// Collective. `load_error` is this rank's failure to load the experiment
/// (empty: loaded); `fingerprint` identifies what it loaded (ignored when
/// loading failed) and must equal rank 0's; `threads` (≥ 1) are its slots.
RankAgreement agree_on_experiment(const RankGroup& ranks, const std::string& load_error, std::uint64_t fingerprint,
                                  int threads);

/// A worker rank's whole life: evaluates what rank 0 sends, `threads` at a
/// time, until rank 0 stops it, and returns the exit status rank 0 sent.
/// Ignores SIGINT and SIGTERM: mpirun passes Ctrl-C on as SIGTERM to every
/// rank, and rank 0, which then ends the run at the next iteration boundary
/// (checkpoint, exit 128 + signal), needs the workers until it stops them.
/// On an error it prints it (naming the rank) and ends every rank with
/// `failure_code` (MPI_Abort): the ranks cannot agree to stop any more.
int run_worker_rank(const MpiSession& session, const ScenarioModel& model, int threads, int failure_code);

}  // namespace safeprio::engine
