#include "run_directory.hpp"

#include "safeprio/engine/experiment/experiment.hpp"
#include "safeprio/optimize/text.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace safeprio::engine {
namespace {

namespace fs = std::filesystem;

fs::path checkpoint_path(const fs::path& dir) { return dir / "checkpoint.json"; }

// log.csv must still hold what the checkpoint says was written: the header
// and c.log_rows complete rows in its first c.log_bytes bytes. What follows
// (rows written after that checkpoint, maybe a torn one) is cut off.
void truncate_log(const fs::path& log, const std::string& header, const Checkpoint& c, const std::string& checkpoint) {
  std::ifstream in(log, std::ios::binary);
  if (!in) throw CheckpointError(log.string() + ": missing, but " + checkpoint + " needs its first " +
                                 std::to_string(c.log_rows) + " rows");
  // The size comes from a file: checked before anything is allocated for it.
  std::error_code error;
  const std::uintmax_t size = fs::file_size(log, error);
  if (error || size < c.log_bytes)
    throw CheckpointError(log.string() + ": does not start with the header and the " + std::to_string(c.log_rows) +
                          " rows (" + std::to_string(c.log_bytes) + " bytes) that " + checkpoint + " records: it has " +
                          (error ? "an unknown size" : "only " + std::to_string(size) + " bytes") +
                          "; the run directory was modified");
  std::string prefix(c.log_bytes, '\0');
  in.read(prefix.data(), static_cast<std::streamsize>(prefix.size()));
  const auto lines = std::count(prefix.begin(), prefix.end(), '\n');
  if (static_cast<std::uint64_t>(in.gcount()) != c.log_bytes || prefix.rfind(header + '\n', 0) != 0 ||
      lines != c.log_rows + 1 || (!prefix.empty() && prefix.back() != '\n'))
    throw CheckpointError(log.string() + ": does not start with the header and the " + std::to_string(c.log_rows) +
                          " rows (" + std::to_string(c.log_bytes) + " bytes) that " + checkpoint +
                          " records; the run directory was modified");
  in.close();
  if (::truncate(log.c_str(), static_cast<off_t>(c.log_bytes)) != 0)
    throw optimize::WriteError(log.string() + ": cannot cut back to the checkpoint's " + std::to_string(c.log_bytes) +
                               " bytes: " + std::strerror(errno));
}

// The files a run writes; a directory holding any of them holds a run.
constexpr const char* kRunFiles[] = {"config.yaml", "log.csv",          "checkpoint.json",
                                     "result.json", "best_rollout.csv", "robust_rollouts.csv"};

bool present(const fs::path& path) {
  std::error_code error;
  return fs::exists(path, error);
}

// Temporaries a killed session left (optimize::write_file_atomic's NAME.tmp).
void remove_temporaries(const fs::path& dir) {
  for (const char* file : kRunFiles) {
    std::error_code error;
    fs::remove(dir / (std::string(file) + ".tmp"), error);
  }
}

}  // namespace

RunDirectory::Lock::Lock(const fs::path& dir) : file_(dir / "lock") {
  std::error_code error;
  fs::create_directories(dir, error);
  if (error) throw optimize::WriteError(dir.string() + ": cannot create the run directory: " + error.message());
  // flock is released by the kernel when the holder dies, so a lock file left
  // by a crashed run is free; the pid inside only names the holder. The
  // inode check catches a holder that removed the file while we opened it.
  for (;;) {
    fd_ = ::open(file_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw optimize::WriteError(file_.string() + ": cannot create the lock file: " + std::strerror(errno));
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int why = errno;
      char pid[32] = {};
      const ssize_t n = ::pread(fd_, pid, sizeof pid - 1, 0);
      ::close(fd_);
      fd_ = -1;
      if (why == EWOULDBLOCK)
        throw RunDirectoryError(dir.string() + ": in use by another safeprio process (pid " +
                                (n > 0 ? std::string(pid, static_cast<std::size_t>(n)) : std::string("unknown")) +
                                ", " + file_.string() + "); wait for it to finish or choose another directory");
      throw optimize::WriteError(file_.string() + ": cannot lock: " + std::strerror(why));
    }
    struct stat held {}, named {};
    if (::fstat(fd_, &held) == 0 && ::stat(file_.c_str(), &named) == 0 && held.st_ino == named.st_ino) break;
    ::close(fd_);
  }
  const std::string pid = std::to_string(::getpid());
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    const int why = errno;
    ::close(fd_);
    throw optimize::WriteError(file_.string() + ": cannot write the lock file: " + std::strerror(why));
  }
}

RunDirectory::Lock::~Lock() {
  if (fd_ < 0) return;
  ::unlink(file_.c_str());
  ::close(fd_);
}

RunDirectory::Lock::Lock(Lock&& other) noexcept : file_(std::move(other.file_)), fd_(other.fd_) { other.fd_ = -1; }

RunDirectoryState RunDirectory::state(const std::string& dir) {
  const fs::path path(dir);
  std::error_code error;
  if (!fs::is_directory(path, error)) return RunDirectoryState::kAbsent;
  if (present(checkpoint_path(path))) return RunDirectoryState::kCheckpointed;
  if (present(path / "result.json") && present(path / "best_rollout.csv")) return RunDirectoryState::kComplete;
  return RunDirectoryState::kNoRun;
}

RunDirectory::RunDirectory(Lock lock, fs::path dir, RunFingerprint fingerprint, optimize::AppendFile log,
                           std::uint64_t log_bytes, long log_rows)
    : lock_(std::move(lock)),
      dir_(std::move(dir)),
      checkpoint_file_(checkpoint_path(dir_).string()),
      fingerprint_(std::move(fingerprint)),
      log_(std::move(log)),
      log_bytes_(log_bytes),
      log_rows_(log_rows) {}

RunDirectory RunDirectory::start(Lock lock, const std::string& dir, const std::string& config,
                                 RunFingerprint fingerprint, int dimension, bool force, Checkpoint checkpoint) {
  const fs::path path(dir);
  remove_temporaries(path);
  if (!force) {
    for (const char* file : kRunFiles) {
      if (!present(path / file)) continue;
      const bool resumable = present(checkpoint_path(path));
      throw RunDirectoryError(dir + ": holds a run already (" + file + (resumable ? ", resumable" : "") +
                              "); use --resume to continue it, --force to replace it, or another --out directory");
    }
  }
  // Files of an earlier run here would not belong to this one; the
  // checkpoint goes first, so that a crash in between leaves no resumable run.
  for (const char* stale : {"checkpoint.json", "result.json", "best_rollout.csv", "robust_rollouts.csv", "audit.json"}) {
    std::error_code error;
    fs::remove(path / stale, error);
    if (error) throw optimize::WriteError((path / stale).string() + ": cannot remove: " + error.message());
  }
  optimize::write_file_atomic(path / "config.yaml", config, optimize::Durability::kSync);
  const std::string header = log_header(dimension) + '\n';
  optimize::AppendFile log(path / "log.csv", true);
  log.append(header);
  RunDirectory run(std::move(lock), path, std::move(fingerprint), std::move(log), header.size(), 0);
  run.write_checkpoint(std::move(checkpoint));
  return run;
}

Checkpoint RunDirectory::read_checkpoint(const std::string& dir, const RunFingerprint& fingerprint) {
  const std::string file = checkpoint_path(dir).string();
  Checkpoint c = engine::read_checkpoint(file);
  require_same_experiment(c.fingerprint, fingerprint, file);
  return c;
}

RunDirectory RunDirectory::resume(Lock lock, const std::string& dir, RunFingerprint fingerprint, int dimension,
                                  const Checkpoint& checkpoint) {
  const fs::path path(dir);
  remove_temporaries(path);
  truncate_log(path / "log.csv", log_header(dimension), checkpoint, checkpoint_path(path).string());
  optimize::AppendFile log(path / "log.csv", false);
  return RunDirectory(std::move(lock), path, std::move(fingerprint), std::move(log), checkpoint.log_bytes,
                      checkpoint.log_rows);
}

void RunDirectory::append_log(const std::string& rows) {
  log_.append(rows);
  log_bytes_ += rows.size();
  log_rows_ += static_cast<long>(std::count(rows.begin(), rows.end(), '\n'));
}

void RunDirectory::write_checkpoint(Checkpoint checkpoint) const {
  checkpoint.fingerprint = fingerprint_;
  checkpoint.log_bytes = log_bytes_;
  checkpoint.log_rows = log_rows_;
  log_.sync();  // what the checkpoint records is on disk before the checkpoint is
  engine::write_checkpoint(checkpoint_file_, checkpoint);
}

void RunDirectory::write_result(const nlohmann::json& result, const TimeSeries& best_rollout,
                                const TimeSeries* robust_rollouts) const {
  log_.sync();
  // robust_rollouts.csv first: a directory holding result.json and best_rollout.csv counts as complete.
  if (robust_rollouts)
    optimize::write_file_atomic(dir_ / "robust_rollouts.csv", robust_rollouts->csv(), optimize::Durability::kSync);
  optimize::write_file_atomic(dir_ / "result.json", result.dump(2) + "\n", optimize::Durability::kSync);
  optimize::write_file_atomic(dir_ / "best_rollout.csv", best_rollout.csv(), optimize::Durability::kSync);
  // The run is complete: nothing to resume.
  if (::unlink(checkpoint_file_.c_str()) != 0 && errno != ENOENT)
    throw optimize::WriteError(checkpoint_file_ + ": cannot remove: " + std::strerror(errno));
  optimize::sync_folder(dir_);
}

}  // namespace safeprio::engine
