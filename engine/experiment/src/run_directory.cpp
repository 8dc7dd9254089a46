#include "run_directory.hpp"

#include "safeprio/engine/experiment/experiment.hpp"
#include "safeprio/optimize/text.hpp"

#include <algorithm>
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
  std::string prefix(c.log_bytes, '\0');
  in.read(prefix.data(), static_cast<std::streamsize>(prefix.size()));
  const auto lines = std::count(prefix.begin(), prefix.end(), '\n');
  if (static_cast<std::uint64_t>(in.gcount()) != c.log_bytes || prefix.rfind(header + '\n', 0) != 0 ||
      lines != c.log_rows + 1 || (!prefix.empty() && prefix.back() != '\n'))
    throw CheckpointError(log.string() + ": does not start with the header and the " + std::to_string(c.log_rows) +
                          " rows (" + std::to_string(c.log_bytes) + " bytes) that " + checkpoint +
                          " records; the run directory was modified");
  in.close();
  fs::resize_file(log, c.log_bytes);
}

std::ofstream& checked(std::ofstream& log, const fs::path& path) {
  if (!log) throw std::runtime_error(path.string() + ": cannot write");
  return log;
}

}  // namespace

RunDirectory::RunDirectory(fs::path dir, RunFingerprint fingerprint, std::ofstream log, std::uint64_t log_bytes,
                           long log_rows)
    : dir_(std::move(dir)),
      checkpoint_file_(checkpoint_path(dir_).string()),
      fingerprint_(std::move(fingerprint)),
      log_(std::move(log)),
      log_bytes_(log_bytes),
      log_rows_(log_rows) {}

RunDirectory RunDirectory::start(const std::string& dir, const std::string& config, RunFingerprint fingerprint,
                                 int dimension) {
  const fs::path path(dir);
  fs::create_directories(path);
  // Files of an earlier run here would not belong to this one.
  for (const char* stale : {"checkpoint.json", "result.json", "best_rollout.csv"}) fs::remove(path / stale);
  optimize::write_text(path / "config.yaml", config);
  const std::string header = log_header(dimension);
  std::ofstream log(path / "log.csv", std::ios::binary | std::ios::trunc);
  log << header << '\n';
  checked(log, path / "log.csv");
  return RunDirectory(path, std::move(fingerprint), std::move(log), header.size() + 1, 0);
}

Checkpoint RunDirectory::read_checkpoint(const std::string& dir, const RunFingerprint& fingerprint) {
  const std::string file = checkpoint_path(dir).string();
  Checkpoint c = engine::read_checkpoint(file);
  require_same_experiment(c.fingerprint, fingerprint, file);
  return c;
}

RunDirectory RunDirectory::resume(const std::string& dir, RunFingerprint fingerprint, int dimension,
                                  const Checkpoint& checkpoint) {
  const fs::path path(dir);
  truncate_log(path / "log.csv", log_header(dimension), checkpoint, checkpoint_path(path).string());
  std::ofstream log(path / "log.csv", std::ios::binary | std::ios::app);
  checked(log, path / "log.csv");
  return RunDirectory(path, std::move(fingerprint), std::move(log), checkpoint.log_bytes, checkpoint.log_rows);
}

void RunDirectory::append_log(const std::string& rows) {
  log_ << rows;
  log_bytes_ += rows.size();
  log_rows_ += static_cast<long>(std::count(rows.begin(), rows.end(), '\n'));
  log_.flush();
  checked(log_, dir_ / "log.csv");
}

void RunDirectory::write_checkpoint(Checkpoint checkpoint) const {
  checkpoint.fingerprint = fingerprint_;
  checkpoint.log_bytes = log_bytes_;
  checkpoint.log_rows = log_rows_;
  engine::write_checkpoint(checkpoint_file_, checkpoint);
}

void RunDirectory::write_result(const nlohmann::json& result, const TimeSeries& best_rollout) const {
  optimize::write_text(dir_ / "result.json", result.dump(2) + "\n");
  best_rollout.write_csv((dir_ / "best_rollout.csv").string());
  fs::remove(dir_ / "checkpoint.json");  // the run is complete: nothing to resume
}

}  // namespace safeprio::engine
