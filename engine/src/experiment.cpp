#include "safeprio/engine/experiment.hpp"

#include "safeprio/engine/checkpoint.hpp"
#include "safeprio/optimize/random.hpp"

#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>
#include <oneapi/tbb/task_group.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <mutex>
#include <ostream>
#include <sstream>

namespace safeprio::engine {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

nlohmann::json to_json(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

// NaN and infinities are not JSON: store null.
nlohmann::json number(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }

double diagnostic(const optimize::Optimizer& optimizer, const std::string& name) {
  for (const auto& [key, value] : optimizer.diagnostics())
    if (key == name) return value;
  return kNaN;
}

std::string csv_number(double x) {
  if (std::isnan(x)) return "nan";
  std::ostringstream out;
  out << std::setprecision(17) << x;
  return out.str();
}

// This iteration's best candidate: the highest fitness among those with an
// objective, else the least violation.
const optimize::Evaluation& iteration_best(const std::vector<optimize::Evaluation>& evaluations) {
  const optimize::Evaluation* best = &evaluations.front();
  for (const auto& e : evaluations) {
    const bool e_has = e.objective_evaluated && std::isfinite(e.f);
    const bool b_has = best->objective_evaluated && std::isfinite(best->f);
    if ((e_has && !b_has) || (e_has && b_has && e.f < best->f) || (!e_has && !b_has && e.violation() < best->violation()))
      best = &e;
  }
  return *best;
}

void count_evaluations(LogTracker& tracker, const std::vector<optimize::Evaluation>& evaluations) {
  for (const auto& e : evaluations) {
    ++tracker.evaluations;
    if (!e.objective_evaluated || !std::isfinite(e.f)) continue;
    ++tracker.objective_evaluations;
    const double phi = fitness_from_objective(e.f);
    tracker.best_fitness = std::max(tracker.best_fitness, phi);
    if (e.feasible()) tracker.best_feasible = std::max(tracker.best_feasible, phi);
  }
}

// One log.csv row, after count_evaluations() has seen this iteration.
void append_log_row(std::string& rows, int rep, int dimension, const LogTracker& tracker,
                    const optimize::Optimizer& optimizer, const std::vector<optimize::Evaluation>& evaluations) {
  const auto& b = iteration_best(evaluations);
  const double fitness = b.objective_evaluated ? fitness_from_objective(b.f) : kNaN;
  auto finite_or_nan = [](double x) { return std::isfinite(x) ? x : kNaN; };
  std::ostringstream log;
  log << rep << ',' << tracker.iteration << ',' << tracker.evaluations << ',' << tracker.objective_evaluations << ','
      << csv_number(diagnostic(optimizer, "sigma")) << ',' << csv_number(diagnostic(optimizer, "axis_ratio")) << ','
      << csv_number(fitness) << ',' << csv_number(finite_or_nan(tracker.best_fitness)) << ','
      << csv_number(finite_or_nan(tracker.best_feasible)) << ',' << csv_number(b.violation()) << ','
      << b.violated_count();
  const Eigen::VectorXd mean = optimizer.mean(), sd = optimizer.standard_deviations();
  // Methods without a search distribution leave these columns NaN.
  for (int i = 0; i < dimension; ++i) log << ',' << csv_number(i < mean.size() ? mean(i) : kNaN);
  for (int i = 0; i < dimension; ++i) log << ',' << csv_number(i < sd.size() ? sd(i) : kNaN);
  log << '\n';
  rows += log.str();
}

nlohmann::json model_json(const ScenarioModel& model) {
  const Scenario& s = model.scenario();
  nlohmann::json joints = nlohmann::json::array();
  const auto names = model.robot().joint_names();
  for (int j = 0; j < model.dof(); ++j)
    joints.push_back({{"name", names[static_cast<std::size_t>(j)]},
                      {"lower", number(model.joint_lower()(j))},
                      {"upper", number(model.joint_upper()(j))},
                      {"velocity", number(model.velocity_limits()(j))},
                      {"effort", number(model.torque_limits()(j))}});
  nlohmann::json tasks = nlohmann::json::array();
  for (const auto& t : s.tasks) tasks.push_back(t.name);
  nlohmann::json obstacles = nlohmann::json::array();
  for (const auto& o : s.obstacles) {
    nlohmann::json item = {{"name", o.name}};
    switch (o.type) {
      case ObstacleType::kBox:
        item["type"] = "box";
        item["half_extents"] = to_json(o.half_extents_m);
        break;
      case ObstacleType::kSphere:
        item["type"] = "sphere";
        item["radius"] = o.radius_m;
        break;
      case ObstacleType::kPlane:
        item["type"] = "plane";
        item["normal"] = to_json(o.normal);
        item["offset"] = o.offset_m;
        break;
    }
    item["center"] = to_json(o.pose.translation_m);
    nlohmann::json rotation = nlohmann::json::array();
    for (int r = 0; r < 3; ++r) rotation.push_back(to_json(o.pose.rotation.row(r).transpose()));
    item["rotation"] = rotation;
    obstacles.push_back(item);
  }
  return {{"joints", joints},
          {"tasks", tasks},
          {"checkpoints", model.check_point_labels()},
          {"obstacles", obstacles},
          {"clearance_m", s.constraints.clearance_m}};
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
  out << text;
}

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

// A repetition between iterations; owned by one thread at a time.
struct Repetition {
  int rep = 0;
  std::uint64_t seed = 0;
  std::unique_ptr<optimize::Optimizer> optimizer;
  LogTracker tracker;
  std::string rows;  ///< log rows since the last snapshot
  long evaluations_since_snapshot = 0;
  double wall_before_s = 0.0;  ///< spent in earlier sessions
  Clock::time_point running_since;
  bool finished() const { return !optimizer->stop().empty(); }
};

// A repetition's figures for the progress line, copied at its iteration
// boundaries (its tracker belongs to the thread running it).
struct RepetitionProgress {
  bool running = false;
  long evaluations = 0;
  double best_feasible = -std::numeric_limits<double>::infinity();
  double sigma = kNaN;
  int violated = 0;  ///< of the last candidate
};

// Runs the repetitions concurrently on the batch evaluator's arena and owns
// everything they share: the snapshots (checkpoint.json), log.csv (written
// one complete repetition at a time, in order, so its bytes do not depend on
// scheduling) and the progress line. All of it under one mutex.
class Driver {
 public:
  Driver(const ScenarioModel& model, const ExperimentOptions& options, const RolloutProblem& problem,
         const BatchEvaluator& batch, const optimize::OptimizerSettings& settings, Clock::time_point started)
      : model_(model),
        options_(options),
        problem_(problem),
        batch_(batch),
        settings_(settings),
        started_(started) {}

  /// Runs (or continues) every repetition; fills out.repetitions, or the
  /// status of a stopped run after writing its checkpoint.
  void run(ExperimentResult& out);
  int resumes() const { return resumes_; }
  /// Wall time of this run over all its sessions.
  double wall_s() const { return wall_before_s_ + seconds_since(started_); }
  long simulated_steps() const { return steps_before_ + problem_.simulated_steps(); }

 private:
  const Scenario& scenario() const { return model_.scenario(); }
  bool writing() const { return !options_.out_dir.empty(); }
  fs::path path(const char* file) const { return fs::path(options_.out_dir) / file; }

  void prepare();
  std::unique_ptr<optimize::Optimizer> make_optimizer(std::uint64_t seed) const;
  void run_all(const std::vector<int>& queue);
  void run_repetition(Repetition& r);
  bool stop_requested();
  void request_stop(RunStatus cause);

  // These need mutex_ held.
  void snapshot_locked(Repetition& r, nlohmann::json state);
  void flush_finished_locked();
  void checkpoint_locked();
  void progress_locked(bool force);

  const ScenarioModel& model_;
  const ExperimentOptions& options_;
  const RolloutProblem& problem_;
  const BatchEvaluator& batch_;
  optimize::OptimizerSettings settings_;
  const Clock::time_point started_;
  RunFingerprint fingerprint_;
  std::string checkpoint_file_;

  std::vector<Repetition> reps_;
  std::atomic<long> session_evaluations_{0};
  std::atomic<int> stop_cause_{static_cast<int>(RunStatus::kComplete)};

  std::mutex mutex_;
  std::vector<RepetitionCheckpoint> snapshots_;
  std::vector<bool> finished_;
  std::vector<RepetitionProgress> progress_;
  std::exception_ptr error_;
  int flushed_ = 0;  ///< repetitions whose rows are in log.csv
  std::ofstream log_;
  std::uint64_t log_bytes_ = 0;
  long log_rows_ = 0;
  double wall_before_s_ = 0.0;
  long steps_before_ = 0;
  int resumes_ = 0;
  long evaluations_at_start_ = 0;
  Clock::time_point last_progress_{};
};

std::unique_ptr<optimize::Optimizer> Driver::make_optimizer(std::uint64_t seed) const {
  optimize::OptimizerSettings settings = settings_;
  settings.seed = seed;
  try {
    return optimize::make_optimizer(scenario().optimizer.algorithm, settings);
  } catch (const std::invalid_argument& e) {
    throw ScenarioError(scenario().error_prefix("optimizer.algorithm") + e.what());
  }
}

// Opens the run directory afresh or from its checkpoint, and builds every
// repetition's optimizer (restored where the checkpoint has one).
void Driver::prepare() {
  const Scenario& s = scenario();
  const int n = s.parameter_count();
  const std::string config = to_yaml(s);
  fingerprint_ = {fnv1a64_hex(config), s.optimizer.algorithm, s.seed, s.optimizer.budget, s.repetitions,
                  options_.version};
  snapshots_.assign(static_cast<std::size_t>(s.repetitions), {});
  finished_.assign(static_cast<std::size_t>(s.repetitions), false);
  progress_.assign(static_cast<std::size_t>(s.repetitions), {});

  if (!writing() && (options_.resume || options_.stop_after > 0 || options_.interrupt))
    throw std::invalid_argument("run_experiment: resume, stop_after and interrupt need an output directory");
  if (writing()) {
    checkpoint_file_ = path("checkpoint.json").string();
    const std::string header = log_header(n);
    if (options_.resume) {
      Checkpoint c = read_checkpoint(checkpoint_file_);
      require_same_experiment(c.fingerprint, fingerprint_, checkpoint_file_);
      truncate_log(path("log.csv"), header, c, checkpoint_file_);
      log_bytes_ = c.log_bytes;
      log_rows_ = c.log_rows;
      wall_before_s_ = c.wall_s;
      steps_before_ = c.simulated_steps;
      resumes_ = c.resumes + 1;
      snapshots_ = std::move(c.repetitions);
      log_.open(path("log.csv"), std::ios::binary | std::ios::app);
    } else {
      fs::create_directories(options_.out_dir);
      // Files of an earlier run here would not belong to this one.
      for (const char* stale : {"checkpoint.json", "result.json", "best_rollout.csv"}) fs::remove(path(stale));
      write_text(path("config.yaml"), config);
      log_.open(path("log.csv"), std::ios::binary | std::ios::trunc);
      log_ << header << '\n';
      log_bytes_ = header.size() + 1;
    }
    if (!log_) throw std::runtime_error(path("log.csv").string() + ": cannot write");
  }

  for (int rep = 0; rep < s.repetitions; ++rep) {
    Repetition r;
    r.rep = rep;
    r.seed = optimize::repetition_seed(s.seed, static_cast<std::uint64_t>(rep));
    r.optimizer = make_optimizer(r.seed);
    const RepetitionCheckpoint& snapshot = snapshots_[static_cast<std::size_t>(rep)];
    if (snapshot.started()) {
      try {
        r.optimizer->set_state(snapshot.optimizer_state);
      } catch (const std::exception& e) {
        throw CheckpointError(checkpoint_file_ + ": repetitions[" + std::to_string(rep) +
                              "].optimizer_state: not a valid " + s.optimizer.algorithm + " state: " + e.what());
      }
      r.tracker = snapshot.tracker;
      progress_[static_cast<std::size_t>(rep)].evaluations = r.tracker.evaluations;
      progress_[static_cast<std::size_t>(rep)].best_feasible = r.tracker.best_feasible;
      r.wall_before_s = snapshot.wall_s;
      finished_[static_cast<std::size_t>(rep)] = r.finished();
      evaluations_at_start_ += r.tracker.evaluations;
    }
    reps_.push_back(std::move(r));
  }
  std::lock_guard lock(mutex_);
  flush_finished_locked();
}

bool Driver::stop_requested() {
  if (options_.interrupt && options_.interrupt->load() != 0) request_stop(RunStatus::kInterrupted);
  return stop_cause_.load() != static_cast<int>(RunStatus::kComplete);
}

void Driver::request_stop(RunStatus cause) {
  int none = static_cast<int>(RunStatus::kComplete);
  stop_cause_.compare_exchange_strong(none, static_cast<int>(cause));
}

void Driver::run_repetition(Repetition& r) {
  r.running_since = Clock::now();
  const optimize::EvaluationMode mode = r.optimizer->evaluation_mode();
  const int n = scenario().parameter_count();
  {
    std::lock_guard lock(mutex_);
    progress_[static_cast<std::size_t>(r.rep)].running = true;
  }
  while (r.optimizer->stop().empty() && !stop_requested()) {
    const std::vector<Eigen::VectorXd> candidates = r.optimizer->ask();
    std::vector<optimize::Evaluation> evaluations;
    // Isolated, so that a thread waiting for this batch does not pick up
    // another repetition's whole loop meanwhile (this one would wait for it).
    tbb::this_task_arena::isolate([&] { evaluations = batch_.evaluate(candidates, mode); });
    try {
      r.optimizer->tell(candidates, evaluations);
    } catch (const std::invalid_argument& e) {
      throw ScenarioError(scenario().error_prefix("optimizer.start") + e.what());
    }
    count_evaluations(r.tracker, evaluations);
    if (writing()) append_log_row(r.rows, r.rep, n, r.tracker, *r.optimizer, evaluations);
    ++r.tracker.iteration;

    const long done = static_cast<long>(evaluations.size());
    r.evaluations_since_snapshot += done;
    const long session = session_evaluations_.fetch_add(done) + done;
    if (options_.stop_after > 0 && session >= options_.stop_after) request_stop(RunStatus::kStopped);
    const bool periodic = writing() && options_.checkpoint_every > 0 &&
                          r.evaluations_since_snapshot >= options_.checkpoint_every && r.optimizer->stop().empty();
    nlohmann::json state = periodic ? r.optimizer->state() : nlohmann::json();
    std::lock_guard lock(mutex_);
    auto& p = progress_[static_cast<std::size_t>(r.rep)];
    p.evaluations = r.tracker.evaluations;
    p.best_feasible = r.tracker.best_feasible;
    p.sigma = diagnostic(*r.optimizer, "sigma");
    p.violated = evaluations.back().violated_count();
    if (periodic) {
      snapshot_locked(r, std::move(state));
      checkpoint_locked();
    }
    progress_locked(false);
  }
}

void Driver::snapshot_locked(Repetition& r, nlohmann::json state) {
  RepetitionCheckpoint& snapshot = snapshots_[static_cast<std::size_t>(r.rep)];
  snapshot.optimizer_state = std::move(state);
  snapshot.tracker = r.tracker;
  snapshot.log_rows += r.rows;
  snapshot.wall_s = r.wall_before_s + seconds_since(r.running_since);
  r.rows.clear();
  r.evaluations_since_snapshot = 0;
}

void Driver::flush_finished_locked() {
  if (!writing()) return;
  const int count = static_cast<int>(finished_.size());
  bool wrote = false;
  for (; flushed_ < count && finished_[static_cast<std::size_t>(flushed_)]; ++flushed_) {
    std::string& rows = snapshots_[static_cast<std::size_t>(flushed_)].log_rows;
    log_ << rows;
    log_bytes_ += rows.size();
    log_rows_ += static_cast<long>(std::count(rows.begin(), rows.end(), '\n'));
    rows.clear();
    wrote = true;
  }
  if (wrote) log_.flush();
  if (!log_) throw std::runtime_error(path("log.csv").string() + ": cannot write");
}

void Driver::checkpoint_locked() {
  Checkpoint c;
  c.fingerprint = fingerprint_;
  c.log_bytes = log_bytes_;
  c.log_rows = log_rows_;
  c.simulated_steps = simulated_steps();
  c.wall_s = wall_s();
  c.resumes = resumes_;
  c.repetitions = snapshots_;
  write_checkpoint(checkpoint_file_, c);
}

// "evals 230/400 (1/4 reps done)  best feasible 1.234  rep 2: sigma 0.12 violated 0  ...  ETA 12 s".
void Driver::progress_locked(bool force) {
  if (!options_.progress || !options_.progress_stream) return;
  const auto now = Clock::now();
  if (!force && now - last_progress_ < std::chrono::milliseconds(200)) return;
  last_progress_ = now;
  const Scenario& s = scenario();
  long evaluations = 0;
  double best_feasible = -std::numeric_limits<double>::infinity();
  int done = 0;
  for (const auto& p : progress_) {
    evaluations += p.evaluations;
    best_feasible = std::max(best_feasible, p.best_feasible);
  }
  for (bool f : finished_) done += f ? 1 : 0;
  const long total = s.optimizer.budget * s.repetitions;
  std::ostringstream line;
  line << std::setprecision(6) << "\revals " << evaluations << "/" << total << " (" << done << "/" << s.repetitions
       << " reps done)  best feasible "
       << (std::isfinite(best_feasible) ? std::to_string(best_feasible) : std::string("none"));
  int shown = 0;
  for (std::size_t i = 0; i < progress_.size(); ++i) {
    if (!progress_[i].running) continue;
    if (++shown > 4) {
      line << "  ...";
      break;
    }
    line << "  rep " << i + 1 << ": sigma ";
    if (std::isnan(progress_[i].sigma))
      line << '-';  // no iteration yet, or a method without one
    else
      line << progress_[i].sigma;
    line << " violated " << progress_[i].violated;
  }
  const double session = static_cast<double>(evaluations - evaluations_at_start_);
  const double left = static_cast<double>(std::max(0L, total - evaluations));
  line << "  ETA " << std::lround(session > 0 ? seconds_since(started_) * left / session : 0.0) << " s   ";
  *options_.progress_stream << line.str() << std::flush;
}

void Driver::run_all(const std::vector<int>& queue) {
  std::atomic<std::size_t> next{0};
  auto runner = [&] {
    for (std::size_t k; !stop_requested() && (k = next.fetch_add(1)) < queue.size();) {
      Repetition& r = reps_[static_cast<std::size_t>(queue[k])];
      try {
        run_repetition(r);
        nlohmann::json state = r.optimizer->state();
        std::lock_guard lock(mutex_);
        progress_[static_cast<std::size_t>(r.rep)].running = false;
        snapshot_locked(r, std::move(state));
        if (r.finished()) {
          finished_[static_cast<std::size_t>(r.rep)] = true;
          flush_finished_locked();
          if (writing() && options_.checkpoint_every > 0) checkpoint_locked();
        }
      } catch (...) {
        // Kept for run_all to rethrow; the stop request only ends the other loops.
        std::lock_guard lock(mutex_);
        if (!error_) error_ = std::current_exception();
        request_stop(RunStatus::kInterrupted);
        return;
      }
    }
  };
  // Repetitions are taken in order, so log.csv can be written early; each
  // one's candidates share the same threads (nested parallelism).
  // With remote slots, enough repetitions run to keep them busy too.
  const int runners =
      static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(batch_.concurrency()), queue.size()));
  if (runners <= 1) {
    runner();
  } else {
    batch_.execute([&] {
      tbb::task_group group;
      for (int i = 0; i < runners; ++i) group.run(runner);
      group.wait();
    });
  }
  if (error_) std::rethrow_exception(error_);
}

void Driver::run(ExperimentResult& out) {
  prepare();
  std::vector<int> queue;
  for (const auto& r : reps_)
    if (!r.finished()) queue.push_back(r.rep);
  run_all(queue);
  if (options_.progress && options_.progress_stream) {
    std::lock_guard lock(mutex_);
    progress_locked(true);
    *options_.progress_stream << '\n';
  }
  out.session_evaluations = session_evaluations_.load();
  out.checkpoint_file = checkpoint_file_;
  const bool complete = std::all_of(reps_.begin(), reps_.end(), [](const Repetition& r) { return r.finished(); });
  if (!complete) {
    out.status = static_cast<RunStatus>(stop_cause_.load());
    if (out.status == RunStatus::kInterrupted && options_.interrupt) out.interrupt_signal = options_.interrupt->load();
    std::lock_guard lock(mutex_);
    checkpoint_locked();
    return;
  }

  for (const auto& r : reps_) {
    RepetitionResult result;
    result.rep = r.rep;
    result.seed = r.seed;
    result.optimizer = r.optimizer->result();
    result.wall_s = snapshots_[static_cast<std::size_t>(r.rep)].wall_s;
    out.evaluations += result.optimizer.evaluations;
    out.objective_evaluations += result.optimizer.objective_evaluations;
    out.repetitions.push_back(std::move(result));
  }
}

}  // namespace

std::string log_header(int dimension) {
  std::string header =
      "rep,iteration,evaluations,objective_evaluations,sigma,axis_ratio,fitness,best_fitness,best_feasible_fitness,"
      "violation,n_violated";
  for (int i = 0; i < dimension; ++i) header += ",mean_" + std::to_string(i);
  for (int i = 0; i < dimension; ++i) header += ",std_" + std::to_string(i);
  return header;
}

ExperimentResult run_experiment(const ScenarioModel& model, const ExperimentOptions& options) {
  const auto started = Clock::now();
  const Scenario& s = model.scenario();
  auto shared = std::shared_ptr<const ScenarioModel>(&model, [](const ScenarioModel*) {});
  const RolloutProblem problem(shared);
  const BatchEvaluator batch(problem, options.threads, options.remote);

  ExperimentResult out;
  out.start_params = s.optimizer.start;
  out.start = problem.rollout(out.start_params, {});
  const bool needs_feasible_start =
      s.optimizer.algorithm == "cmaes11-constrained" || s.optimizer.algorithm == "cmaes11-restarts";
  if (needs_feasible_start && !out.start.feasible()) {
    std::string violated;
    for (std::size_t i = 0; i < out.start.constraints.size(); ++i)
      if (!(out.start.constraints[i] <= 0.0))
        violated += (violated.empty() ? "" : ", ") + model.constraint_names()[i];
    throw ScenarioError(s.error_prefix("optimizer.start") + "infeasible start for " + s.optimizer.algorithm +
                        " (it needs a feasible start): " + std::to_string(out.start.violated_count()) +
                        " constraints violated: " + violated + (out.start.status.empty() ? "" : "; " + out.start.status));
  }

  optimize::OptimizerSettings settings;
  settings.bounds = s.bounds();
  settings.x0 = s.optimizer.start;
  settings.initial_step = s.optimizer.exploration * settings.bounds.width();
  settings.constraint_count = model.constraint_count();
  settings.max_evaluations = s.optimizer.budget;
  settings.options = s.optimizer.options;

  Driver driver(model, options, problem, batch, settings, started);
  driver.run(out);
  if (out.status != RunStatus::kComplete) return out;

  // Report the best feasible repetition (or the least violated one).
  for (std::size_t i = 0; i < out.repetitions.size(); ++i) {
    const auto& c = out.repetitions[i].optimizer;
    if (out.best_rep < 0) {
      out.best_rep = static_cast<int>(i);
      continue;
    }
    const auto& b = out.repetitions[static_cast<std::size_t>(out.best_rep)].optimizer;
    if ((c.feasible && !b.feasible) || (c.feasible == b.feasible && c.feasible && c.f_best < b.f_best) ||
        (!c.feasible && !b.feasible && c.violation < b.violation))
      out.best_rep = static_cast<int>(i);
  }
  out.best_params = out.repetitions[static_cast<std::size_t>(out.best_rep)].optimizer.x_best;
  // The violations of each repetition's best come from a full rollout (the
  // optimizer may only have seen the constraints up to the first violation);
  // the last rollout is the recorded one of the reported best.
  const std::size_t reps = out.repetitions.size();
  std::vector<RolloutResult> full(reps + 1);
  auto rollout = [&](std::size_t i) {
    full[i] = i < reps ? problem.rollout(out.repetitions[i].optimizer.x_best, {})
                       : problem.rollout(out.best_params, {false, options.record_stride});
  };
  batch.execute([&] { tbb::parallel_for(std::size_t{0}, reps + 1, rollout); });
  for (std::size_t i = 0; i < reps; ++i) {
    out.repetitions[i].violations = full[i].violated_count();
    out.repetitions[i].best_fitness = full[i].fitness;
  }
  out.best = std::move(full[reps]);
  out.simulated_steps = driver.simulated_steps();
  out.wall_s = driver.wall_s();

  nlohmann::json rep_json = nlohmann::json::array();
  for (const auto& r : out.repetitions)
    rep_json.push_back({{"rep", r.rep},
                        {"seed", r.seed},
                        {"best_fitness", number(r.best_fitness)},
                        {"violations", r.violations},
                        {"evaluations", r.optimizer.evaluations},
                        {"objective_evaluations", r.optimizer.objective_evaluations},
                        {"iterations", r.optimizer.iterations},
                        {"stop_reasons", r.optimizer.stop_reasons},
                        {"best_params", to_json(r.optimizer.x_best)}});
  std::vector<double> constraints;
  for (double g : out.best.constraints) constraints.push_back(g);
  out.json = {{"scenario", s.name},
              {"scenario_file", s.source_file},
              {"algo", s.optimizer.algorithm},
              {"seed", s.seed},
              {"version", options.version},
              {"budget", s.optimizer.budget},
              {"exploration", s.optimizer.exploration},
              {"aggregation", aggregation_name(s.constraints.aggregation)},
              {"start_params", to_json(out.start_params)},
              {"start_fitness", number(out.start.fitness)},
              {"start_violations", out.start.violated_count()},
              {"best_params", to_json(out.best_params)},
              {"best_fitness", number(out.best.fitness)},
              {"best_status", out.best.status},
              {"constraints", constraints},
              {"constraint_names", model.constraint_names()},
              {"n_constraints", model.constraint_count()},
              {"violations", out.best.violated_count()},
              {"evaluations", out.evaluations},
              {"objective_evaluations", out.objective_evaluations},
              {"simulated_steps", out.simulated_steps},
              {"repetitions", rep_json},
              {"model", model_json(model)},
              {"wall_s", out.wall_s},
              {"execution",
               {{"threads", batch.threads()},
                {"remote_slots", batch.concurrency() - batch.threads()},
                {"resumes", driver.resumes()}}}};
  if (!options.out_dir.empty()) {
    const fs::path dir(options.out_dir);
    write_text(dir / "result.json", out.json.dump(2) + "\n");
    out.best.series.write_csv((dir / "best_rollout.csv").string());
    fs::remove(dir / "checkpoint.json");  // the run is complete: nothing to resume
  }
  return out;
}

}  // namespace safeprio::engine
