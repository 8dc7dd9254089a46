// Batch evaluation across processes with MPI (docs/MPI.md).
//
// SPMD: every rank loads the same scenario. Rank 0 runs the experiment; its
// BatchEvaluator shares each batch between its own threads and an
// MpiDispatcher, whose one communication thread sends waiting candidates to
// idle worker ranks and stores what they send back. Worker ranks run
// serve_batches() until rank 0 tells them to stop (mpi_run.hpp: the roles
// and how the ranks agree on the experiment first). Candidates and results
// travel as raw bytes (doubles bit for bit), and an evaluation depends only
// on its candidate and mode, so results do not depend on the ranks or the
// schedule. This header does not need <mpi.h>; without MPI in the build
// (SAFEPRIO_WITH_MPI=OFF or MPI not found) MpiSession throws.
#pragma once

#include "safeprio/engine/batch/batch_evaluator.hpp"
#include "safeprio/engine/batch/rank_group.hpp"

#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace safeprio::engine {

/// True when this build can run across processes (SAFEPRIO_HAVE_MPI).
bool mpi_built();

/// MPI from construction to destruction (MPI_Init_thread … MPI_Finalize) on
/// MPI_COMM_WORLD. Asks for MPI_THREAD_SERIALIZED: rank 0 talks from its
/// communication thread, never from two threads at once.
class MpiSession final : public RankGroup {
 public:
  /// Throws std::invalid_argument without MPI in the build, std::runtime_error
  /// when the library cannot give the thread level.
  MpiSession();
  ~MpiSession() override;
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  int rank() const override { return rank_; }
  int size() const override { return size_; }
  int first_failure(bool ok) const override;
  std::uint64_t broadcast(std::uint64_t value) const override;
  std::vector<int> all_gather(int value) const override;
  /// Ends every rank (MPI_Abort): the last resort when ranks cannot agree to stop.
  [[noreturn]] void abort(int code) const;

 private:
  int rank_ = 0;
  int size_ = 1;
};

/// Message counts of a dispatcher, for overhead figures.
struct MpiTraffic {
  long messages = 0;    ///< work messages sent (one result message each)
  long candidates = 0;  ///< whole candidates sent in them
  long rollouts = 0;    ///< single rollouts of a robust problem's candidates sent in them
  std::vector<long> rollouts_by_rank;  ///< of these, per rank (rank 0's entry stays 0)
};

/// Rank 0's remote side: worker rank r has slots[r] evaluation slots (its
/// threads) and gets up to that many waiting items per message: whole
/// candidates, or single rollouts (candidate, k) of a robust problem.
class MpiDispatcher final : public RemoteEvaluator {
 public:
  /// `slots` has one entry per rank (rank 0's is ignored); `dimension` is the
  /// candidates' size. Starts the communication thread. Rank 0 only.
  MpiDispatcher(const MpiSession& session, std::vector<int> slots, int dimension);
  /// finish(exit status 2) unless finish() was called.
  ~MpiDispatcher() override;
  MpiDispatcher(const MpiDispatcher&) = delete;
  MpiDispatcher& operator=(const MpiDispatcher&) = delete;

  int concurrency() const override { return concurrency_; }
  CandidateQueue& queue() const override { return *queue_; }

  /// Lets the in-flight work end, tells every worker to stop (serve_batches
  /// returns `exit_code` there) and joins the communication thread. Must not
  /// run while a batch is being evaluated.
  void finish(int exit_code);
  MpiTraffic traffic() const;

 private:
  struct Channel;  // the communication thread's state, kept out of this header
  std::unique_ptr<CandidateQueue> queue_;
  std::unique_ptr<Channel> channel_;
  int concurrency_ = 0;
  std::thread thread_;
  bool finished_ = false;
};

/// A worker rank's loop: evaluates the candidates rank 0 sends, `threads` at
/// a time, until rank 0 says stop; returns the exit code it sent. An
/// exception thrown by an evaluation goes back to rank 0 as that candidate's
/// error (and ends the run there).
int serve_batches(const MpiSession& session, const RolloutProblem& problem, int threads);

}  // namespace safeprio::engine
