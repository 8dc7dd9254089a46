// The run directory's files (docs/FORMATS.md): config.yaml, log.csv with
// the byte accounting a resume relies on, checkpoint.json, and at the end
// result.json, best_rollout.csv (and robust_rollouts.csv). Not thread-safe: the caller serializes.
//
// Crash safety (docs/RELIABILITY.md): every file but log.csv is replaced
// atomically (optimize/file_output.hpp); log.csv is appended to and fsync'ed
// before a checkpoint records its length, so at every instant checkpoint.json
// describes a prefix of log.csv that is on disk. A lock file (DIR/lock, held
// with flock) keeps a second process out; a crashed holder's lock is free.
#pragma once

#include "safeprio/engine/experiment/checkpoint.hpp"
#include "safeprio/engine/experiment/experiment.hpp"
#include "safeprio/engine/rollout/rollout.hpp"
#include "safeprio/optimize/file_output.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <string>

namespace safeprio::engine {

class RunDirectory {
 public:
  /// Locks `dir` (created if missing); throws RunDirectoryError naming the
  /// process that holds it.
  class Lock {
   public:
    explicit Lock(const std::filesystem::path& dir);
    ~Lock();
    Lock(Lock&& other) noexcept;
    Lock& operator=(Lock&&) = delete;

   private:
    std::filesystem::path file_;
    int fd_ = -1;
  };
  /// A new run in `dir` (locked by `lock`): refuses (RunDirectoryError) a
  /// directory holding run files unless `force`, removes the files an earlier
  /// run left (checkpoint.json, result.json, best_rollout.csv,
  /// robust_rollouts.csv), writes
  /// config.yaml, log.csv's header for `dimension` parameters and
  /// `checkpoint` (unstarted repetitions).
  static RunDirectory start(Lock lock, const std::string& dir, const std::string& config, RunFingerprint fingerprint,
                            int dimension, bool force, Checkpoint checkpoint);
  /// What `dir` holds, for a resume.
  static RunDirectoryState state(const std::string& dir);
  /// dir/checkpoint.json, checked to belong to the experiment `fingerprint`.
  /// Throws CheckpointError.
  static Checkpoint read_checkpoint(const std::string& dir, const RunFingerprint& fingerprint);
  /// Continues the run in `dir` from `checkpoint` (read_checkpoint): cuts
  /// log.csv back to what the checkpoint records (rows written after it, maybe
  /// a torn one, go) and appends from there. Throws CheckpointError when
  /// log.csv does not start with that.
  static RunDirectory resume(Lock lock, const std::string& dir, RunFingerprint fingerprint, int dimension,
                             const Checkpoint& checkpoint);

  const std::string& checkpoint_file() const { return checkpoint_file_; }
  /// Appends complete log.csv rows (written through to the system).
  void append_log(const std::string& rows);
  /// Writes checkpoint.json (atomically and durably, after syncing log.csv)
  /// with this directory's fingerprint and log.csv accounting filled in.
  void write_checkpoint(Checkpoint checkpoint) const;
  /// The run is complete: writes result.json, best_rollout.csv and, when
  /// given (K > 1), robust_rollouts.csv (durably), and then removes
  /// checkpoint.json (nothing to resume).
  void write_result(const nlohmann::json& result, const TimeSeries& best_rollout,
                    const TimeSeries* robust_rollouts = nullptr) const;

 private:
  RunDirectory(Lock lock, std::filesystem::path dir, RunFingerprint fingerprint, optimize::AppendFile log,
               std::uint64_t log_bytes, long log_rows);

  Lock lock_;
  std::filesystem::path dir_;
  std::string checkpoint_file_;
  RunFingerprint fingerprint_;
  optimize::AppendFile log_;
  std::uint64_t log_bytes_;  ///< log.csv's length: header and complete rows
  long log_rows_;            ///< rows (without the header) in it
};

}  // namespace safeprio::engine
