// Checked, crash-safe file output shared by every layer that writes files
// (run directories, reports, baselines; docs/RELIABILITY.md).
//
// A whole file is written to a temporary name in the same folder, every
// write(2) and close(2) checked, optionally fsync'ed, then renamed over the
// target: at every instant the target is either the previous complete file or
// the new complete one. A failure throws WriteError naming the file and the
// system's reason ("No space left on device") and leaves the previous file
// untouched. An append-only file (AppendFile) is for logs whose valid prefix
// is recorded elsewhere (log.csv and checkpoint.json).
//
// Fault injection for tests: when the environment variable
// SAFEPRIO_FAIL_WRITE holds a file name, every write to a file of that name
// (its last path component, or its temporary) fails with ENOSPC.
#pragma once

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace safeprio::optimize {

/// A file could not be written or replaced (an environment fault, not bad
/// input: the CLI exits with 74, sysexits.h EX_IOERR).
class WriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Durability {
  kPlain,  ///< rename only (survives a killed process)
  kSync,   ///< also fsync the file and its folder (survives a power loss)
};

/// Replaces `path` with `bytes` through `path`.tmp and a rename. Throws
/// WriteError; the previous `path`, if any, is then unchanged.
void write_file_atomic(const std::filesystem::path& path, std::string_view bytes,
                       Durability durability = Durability::kPlain);

/// Makes a completed rename or removal in `folder` durable (fsync of the folder).
void sync_folder(const std::filesystem::path& folder);

/// A file open for appending with checked writes.
class AppendFile {
 public:
  /// Opens `path` for appending; `truncate` empties it first. Throws WriteError.
  AppendFile(std::filesystem::path path, bool truncate);
  ~AppendFile();
  AppendFile(AppendFile&& other) noexcept;
  AppendFile& operator=(AppendFile&&) = delete;
  AppendFile(const AppendFile&) = delete;

  /// Writes all of `bytes` at the end (retrying short writes). Throws WriteError.
  void append(std::string_view bytes);
  /// fsync: what was appended survives a power loss. Throws WriteError.
  void sync() const;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
};

}  // namespace safeprio::optimize
