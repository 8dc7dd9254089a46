#include "safeprio/engine/experiment/checkpoint.hpp"

#include "safeprio/optimize/file_output.hpp"
#include "safeprio/optimize/json_number.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

namespace safeprio::engine {
namespace {

using nlohmann::json;
constexpr int kFormatVersion = 1;
constexpr const char* kFormatName = "safeprio-checkpoint";


// Field access with messages "FILE: KEY: expected ..., got ...".
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw CheckpointError(file_ + ": " + key + ": " + what);
  }
  const json& field(const json& object, const std::string& key, const std::string& path) const {
    if (!object.is_object()) fail(path, "expected an object, got " + object.dump());
    const auto it = object.find(key);
    if (it == object.end()) fail(path.empty() ? key : path + "." + key, "missing required key");
    return *it;
  }
  template <class Integer>
  Integer integer(const json& object, const std::string& key, const std::string& path) const {
    const json& v = field(object, key, path);
    if (!v.is_number_integer() || (!v.is_number_unsigned() && v.get<long long>() < 0))
      fail(join(path, key), "expected a non-negative integer, got " + v.dump());
    // No silent wrap into a narrower field (a repetition count of 2^32 + 1 is not 1).
    if (v.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<Integer>::max()))
      fail(join(path, key), "expected an integer <= " + std::to_string(std::numeric_limits<Integer>::max()) + ", got " +
                                v.dump());
    return v.get<Integer>();
  }
  double real(const json& object, const std::string& key, const std::string& path) const {
    const json& v = field(object, key, path);
    if (const auto x = optimize::double_from_json_if(v)) return *x;
    fail(join(path, key), "expected a number or \"nan\"/\"inf\"/\"-inf\", got " + v.dump());
  }
  std::string text(const json& object, const std::string& key, const std::string& path) const {
    const json& v = field(object, key, path);
    if (!v.is_string()) fail(join(path, key), "expected a string, got " + v.dump());
    return v.get<std::string>();
  }
  static std::string join(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }

 private:
  std::string file_;
};

// The tracker starts at −inf: doubles go through the lossless spelling.
json tracker_json(const LogTracker& t) {
  return {{"best_fitness", optimize::double_to_json(t.best_fitness)},
          {"best_feasible_fitness", optimize::double_to_json(t.best_feasible)},
          {"evaluations", t.evaluations},
          {"objective_evaluations", t.objective_evaluations},
          {"iteration", t.iteration},
          {"unsafe_evaluations", t.unsafe_evaluations},
          {"unsafe_violation", optimize::double_to_json(t.unsafe_violation)},
          {"rollouts", t.rollouts},
          {"unsafe_rollouts", t.unsafe_rollouts}};
}

LogTracker tracker_from(const Reader& r, const json& j, const std::string& path) {
  LogTracker t;
  t.best_fitness = r.real(j, "best_fitness", path);
  t.best_feasible = r.real(j, "best_feasible_fitness", path);
  t.evaluations = r.integer<long>(j, "evaluations", path);
  t.objective_evaluations = r.integer<long>(j, "objective_evaluations", path);
  t.iteration = r.integer<long>(j, "iteration", path);
  t.unsafe_evaluations = r.integer<long>(j, "unsafe_evaluations", path);
  t.unsafe_violation = r.real(j, "unsafe_violation", path);
  t.rollouts = r.integer<long>(j, "rollouts", path);
  t.unsafe_rollouts = r.integer<long>(j, "unsafe_rollouts", path);
  return t;
}

}  // namespace

std::string fnv1a64_hex(const std::string& text) {
  std::uint64_t hash = 0xcbf29ce484222325ull;
  for (unsigned char c : text) {
    hash ^= c;
    hash *= 0x100000001b3ull;
  }
  char digits[17];
  std::snprintf(digits, sizeof digits, "%016llx", static_cast<unsigned long long>(hash));
  return digits;
}

json to_json(const Checkpoint& c) {
  json reps = json::array();
  for (std::size_t i = 0; i < c.repetitions.size(); ++i) {
    const auto& r = c.repetitions[i];
    reps.push_back({{"rep", i},
                    {"optimizer_state", r.optimizer_state},
                    {"tracker", tracker_json(r.tracker)},
                    {"log_rows", r.log_rows},
                    {"wall_s", r.wall_s}});
  }
  const auto& f = c.fingerprint;
  return {{"format", kFormatName},
          {"format_version", kFormatVersion},
          {"fingerprint",
           {{"config_hash", f.config_hash},
            {"algo", f.algo},
            {"seed", f.seed},
            {"budget", f.budget},
            {"repetitions", f.repetitions},
            {"version", f.version}}},
          {"log_bytes", c.log_bytes},
          {"log_rows", c.log_rows},
          {"simulated_steps", c.simulated_steps},
          {"wall_s", c.wall_s},
          {"resumes", c.resumes},
          {"repetitions", reps}};
}

Checkpoint checkpoint_from_json(const json& j, const std::string& file) {
  const Reader r(file);
  if (r.text(j, "format", "") != kFormatName) r.fail("format", "expected \"" + std::string(kFormatName) + "\"");
  if (const int v = r.integer<int>(j, "format_version", ""); v != kFormatVersion)
    r.fail("format_version", "expected " + std::to_string(kFormatVersion) + ", got " + std::to_string(v));
  Checkpoint c;
  const json& f = r.field(j, "fingerprint", "");
  c.fingerprint.config_hash = r.text(f, "config_hash", "fingerprint");
  c.fingerprint.algo = r.text(f, "algo", "fingerprint");
  c.fingerprint.seed = r.integer<std::uint64_t>(f, "seed", "fingerprint");
  c.fingerprint.budget = r.integer<long>(f, "budget", "fingerprint");
  c.fingerprint.repetitions = r.integer<int>(f, "repetitions", "fingerprint");
  c.fingerprint.version = r.text(f, "version", "fingerprint");
  c.log_bytes = r.integer<std::uint64_t>(j, "log_bytes", "");
  c.log_rows = r.integer<long>(j, "log_rows", "");
  c.simulated_steps = r.integer<long>(j, "simulated_steps", "");
  c.wall_s = r.real(j, "wall_s", "");
  c.resumes = r.integer<int>(j, "resumes", "");
  const json& reps = r.field(j, "repetitions", "");
  if (!reps.is_array() || static_cast<long>(reps.size()) != c.fingerprint.repetitions)
    r.fail("repetitions", "expected an array of " + std::to_string(c.fingerprint.repetitions) + " entries");
  for (std::size_t i = 0; i < reps.size(); ++i) {
    const std::string path = "repetitions[" + std::to_string(i) + "]";
    RepetitionCheckpoint rep;
    if (r.integer<std::size_t>(reps[i], "rep", path) != i) r.fail(path + ".rep", "expected " + std::to_string(i));
    rep.optimizer_state = r.field(reps[i], "optimizer_state", path);
    if (!rep.optimizer_state.is_null() && !rep.optimizer_state.is_object())
      r.fail(path + ".optimizer_state", "expected an object or null");
    rep.tracker = tracker_from(r, r.field(reps[i], "tracker", path), path + ".tracker");
    rep.log_rows = r.text(reps[i], "log_rows", path);
    rep.wall_s = r.real(reps[i], "wall_s", path);
    c.repetitions.push_back(std::move(rep));
  }
  return c;
}

void write_checkpoint(const std::string& file, const Checkpoint& checkpoint) {
  optimize::write_file_atomic(file, to_json(checkpoint).dump() + '\n', optimize::Durability::kSync);
}

Checkpoint read_checkpoint(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in)
    throw CheckpointError(file + ": no checkpoint to resume from (the run finished, was never checkpointed, or "
                                 "the directory is wrong)");
  // A checkpoint holds optimizer states and unwritten log rows: far below this.
  constexpr std::uintmax_t kMaxBytes = std::uintmax_t{1} << 30;
  std::error_code error;
  if (const std::uintmax_t size = std::filesystem::file_size(file, error); !error && size > kMaxBytes)
    throw CheckpointError(file + ": " + std::to_string(size) + " bytes, more than a checkpoint can be (" +
                          std::to_string(kMaxBytes) + ")");
  std::stringstream text;
  text << in.rdbuf();
  json j;
  try {
    j = json::parse(text.str());
  } catch (const json::exception& e) {  // also a number beyond the double range (out_of_range)
    throw CheckpointError(file + ": corrupt checkpoint (not valid JSON: " + e.what() + ")");
  }
  return checkpoint_from_json(j, file);
}

void require_same_experiment(const RunFingerprint& was, const RunFingerprint& now, const std::string& file) {
  std::string differences;
  auto compare = [&](const char* what, const auto& a, const auto& b) {
    if (a == b) return;
    std::ostringstream item;
    item << what << " was " << a << ", now " << b;
    differences += (differences.empty() ? "" : "; ") + item.str();
  };
  compare("config.yaml hash (the effective scenario)", was.config_hash, now.config_hash);
  compare("algorithm", was.algo, now.algo);
  compare("seed", was.seed, now.seed);
  compare("budget", was.budget, now.budget);
  compare("repetitions", was.repetitions, now.repetitions);
  compare("program version", was.version, now.version);
  if (!differences.empty())
    throw CheckpointError(file + ": cannot resume a different experiment: " + differences +
                          " (resume with the command that started the run)");
}

}  // namespace safeprio::engine
