// The run directory's files (docs/FORMATS.md): config.yaml, log.csv with
// the byte accounting a resume relies on, checkpoint.json, and at the end
// result.json and best_rollout.csv. Not thread-safe: the caller serializes.
#pragma once

#include "safeprio/engine/experiment/checkpoint.hpp"
#include "safeprio/engine/rollout/rollout.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

namespace safeprio::engine {

class RunDirectory {
 public:
  /// A new run in `dir`: creates it, removes the files an earlier run left
  /// (checkpoint.json, result.json, best_rollout.csv), writes config.yaml and
  /// log.csv's header for `dimension` parameters.
  static RunDirectory start(const std::string& dir, const std::string& config, RunFingerprint fingerprint,
                            int dimension);
  /// dir/checkpoint.json, checked to belong to the experiment `fingerprint`.
  /// Throws CheckpointError.
  static Checkpoint read_checkpoint(const std::string& dir, const RunFingerprint& fingerprint);
  /// Continues the run in `dir` from `checkpoint` (read_checkpoint): cuts
  /// log.csv back to what the checkpoint records (rows written after it, maybe
  /// a torn one, go) and appends from there. Throws CheckpointError when
  /// log.csv does not start with that.
  static RunDirectory resume(const std::string& dir, RunFingerprint fingerprint, int dimension,
                             const Checkpoint& checkpoint);

  const std::string& checkpoint_file() const { return checkpoint_file_; }
  /// Appends complete log.csv rows and flushes them.
  void append_log(const std::string& rows);
  /// Writes checkpoint.json (atomically) with this directory's fingerprint and
  /// log.csv accounting filled in.
  void write_checkpoint(Checkpoint checkpoint) const;
  /// The run is complete: writes result.json and best_rollout.csv and removes
  /// checkpoint.json (nothing to resume).
  void write_result(const nlohmann::json& result, const TimeSeries& best_rollout) const;

 private:
  RunDirectory(std::filesystem::path dir, RunFingerprint fingerprint, std::ofstream log, std::uint64_t log_bytes,
               long log_rows);

  std::filesystem::path dir_;
  std::string checkpoint_file_;
  RunFingerprint fingerprint_;
  std::ofstream log_;
  std::uint64_t log_bytes_;  ///< log.csv's length: header and complete rows
  long log_rows_;            ///< rows (without the header) in it
};

}  // namespace safeprio::engine
