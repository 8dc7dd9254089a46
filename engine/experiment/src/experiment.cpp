#include "safeprio/engine/experiment/experiment.hpp"
#include "safeprio/optimize/fork_join.hpp"

#include "progress.hpp"
#include "result_json.hpp"
#include "run_directory.hpp"
#include "scheduler.hpp"

#include "safeprio/engine/experiment/checkpoint.hpp"
#include "safeprio/optimize/random.hpp"

#include <oneapi/tbb/parallel_for.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>

namespace safeprio::engine {
namespace {

// One fresh optimizer per repetition, seeded optimize::repetition_seed(seed, rep).
std::vector<Repetition> new_repetitions(const Scenario& s, const optimize::OptimizerSettings& settings) {
  std::vector<Repetition> reps;
  for (int rep = 0; rep < s.repetitions; ++rep) {
    Repetition r;
    r.rep = rep;
    r.seed = optimize::repetition_seed(s.seed, static_cast<std::uint64_t>(rep));
    optimize::OptimizerSettings seeded = settings;
    seeded.seed = r.seed;
    try {
      r.optimizer = optimize::make_optimizer(s.optimizer.algorithm, seeded);
    } catch (const std::invalid_argument& e) {
      throw ScenarioError(s.error_prefix("optimizer.algorithm") + e.what());
    }
    reps.push_back(std::move(r));
  }
  return reps;
}

void require_feasible_start(const ScenarioModel& model, const RolloutResult& start) {
  if (start.feasible()) return;
  const Scenario& s = model.scenario();
  std::string violated;
  for (std::size_t i = 0; i < start.constraints.size(); ++i)
    if (!(start.constraints[i] <= 0.0)) violated += (violated.empty() ? "" : ", ") + model.constraint_names()[i];
  throw ScenarioError(s.error_prefix("optimizer.start") + "infeasible start for " + s.optimizer.algorithm +
                      " (it needs a feasible start): " + std::to_string(start.violated_count()) +
                      " constraints violated: " + violated + (start.status.empty() ? "" : "; " + start.status));
}

// A robust optimization needs the start feasible on every one of its K rollouts.
void require_robust_feasible_start(const ScenarioModel& model, const RolloutProblem& problem, const BatchEvaluator& batch) {
  const Scenario& s = model.scenario();
  const optimize::Evaluation e = batch.evaluate({s.optimizer.start}, optimize::EvaluationMode::kFull).front();
  if (e.feasible()) return;
  std::string violated;
  int count = 0;
  for (std::size_t i = 0; i < e.g.size(); ++i)
    if (!(e.g[i] <= 0.0)) violated += (count++ ? ", " : "") + model.constraint_names()[i];
  throw ScenarioError(s.error_prefix("optimizer.start") + "infeasible start for " + s.optimizer.algorithm +
                      " (it needs a feasible start): on the " + std::to_string(problem.rollouts()) +
                      " rollouts of robustness, " + std::to_string(count) + " constraints violated: " + violated +
                      (e.status.empty() ? "" : "; " + e.status));
}

// Continues each started repetition of `checkpoint` where it stopped.
void restore(std::vector<Repetition>& reps, const Checkpoint& checkpoint, const std::string& file,
             const std::string& algorithm) {
  for (Repetition& r : reps) {
    const RepetitionCheckpoint& snapshot = checkpoint.repetitions[static_cast<std::size_t>(r.rep)];
    if (!snapshot.started()) continue;
    try {
      r.optimizer->set_state(snapshot.optimizer_state);
    } catch (const std::exception& e) {
      throw CheckpointError(file + ": repetitions[" + std::to_string(r.rep) + "].optimizer_state: not a valid " +
                            algorithm + " state: " + e.what());
    }
    r.tracker = snapshot.tracker;
    r.wall_before_s = snapshot.wall_s;
  }
}

// A resume in a directory without a checkpoint: its config.yaml, if any,
// must be this experiment's.
void require_same_config(const std::string& dir, const std::string& config) {
  const std::filesystem::path file = std::filesystem::path(dir) / "config.yaml";
  std::ifstream in(file, std::ios::binary);
  if (!in) return;
  std::stringstream text;
  text << in.rdbuf();
  if (text.str() != config)
    throw CheckpointError(file.string() + ": cannot resume a different experiment: its scenario differs from this "
                          "one (resume with the command that started the run)");
}

// The best feasible repetition (or the least violated one).
int best_repetition(const std::vector<RepetitionResult>& repetitions) {
  int best = -1;
  for (std::size_t i = 0; i < repetitions.size(); ++i) {
    const auto& c = repetitions[i].optimizer;
    if (best < 0) {
      best = static_cast<int>(i);
      continue;
    }
    const auto& b = repetitions[static_cast<std::size_t>(best)].optimizer;
    if ((c.feasible && !b.feasible) || (c.feasible == b.feasible && c.feasible && c.f_best < b.f_best) ||
        (!c.feasible && !b.feasible && c.violation < b.violation))
      best = static_cast<int>(i);
  }
  return best;
}

// robust_rollouts.csv: the rollouts one after the other, each row led by its
// rollout index k, then best_rollout.csv's columns.
TimeSeries stacked_rollouts(const std::vector<RolloutResult>& rollouts) {
  TimeSeries out;
  out.columns.push_back("rollout");
  const auto& columns = rollouts.front().series.columns;
  out.columns.insert(out.columns.end(), columns.begin(), columns.end());
  for (std::size_t k = 0; k < rollouts.size(); ++k) {
    const TimeSeries& s = rollouts[k].series;
    if (s.columns != columns) throw std::logic_error("stacked_rollouts: rollouts recorded different columns");
    for (std::size_t row = 0; row < s.rows(); ++row) {
      out.values.push_back(static_cast<double>(k));
      out.values.insert(out.values.end(), s.values.begin() + static_cast<std::ptrdiff_t>(row * columns.size()),
                        s.values.begin() + static_cast<std::ptrdiff_t>((row + 1) * columns.size()));
    }
  }
  return out;
}

}  // namespace

ExperimentResult run_experiment(const ScenarioModel& model, const ExperimentOptions& options) {
  const auto started = Clock::now();
  const Scenario& s = model.scenario();
  const RolloutProblem problem(model);
  const BatchEvaluator batch(problem, options.threads, options.remote);

  ExperimentResult out;
  out.start_params = s.optimizer.start;
  out.start = problem.rollout(out.start_params, {});
  const optimize::OptimizerSettings settings = optimizer_settings(model.scenario(), model.constraint_count());
  std::vector<Repetition> reps = new_repetitions(s, settings);
  if (!reps.empty() && reps.front().optimizer->needs_feasible_start()) {
    require_feasible_start(model, out.start);
    if (s.robustness.present) require_robust_feasible_start(model, problem, batch);
  }

  // The run directory, afresh or as the checkpoint left it.
  const bool writing = !options.out_dir.empty();
  if (!writing && (options.resume || options.stop_after > 0 || options.interrupt))
    throw std::invalid_argument("run_experiment: resume, stop_after and interrupt need an output directory");
  std::optional<RunDirectory> directory;
  Checkpoint restored;
  restored.repetitions.resize(static_cast<std::size_t>(s.repetitions));
  if (writing) {
    const std::string config = to_yaml(s);
    RunFingerprint fingerprint{fnv1a64_hex(config), s.optimizer.algorithm, s.seed, s.optimizer.budget,
                               s.repetitions, options.version};
    if (options.resume && RunDirectory::state(options.out_dir) == RunDirectoryState::kAbsent)
      RunDirectory::read_checkpoint(options.out_dir, fingerprint);  // throws: nothing to resume
    // Locked before anything is read, so that what follows sees no other writer.
    RunDirectory::Lock lock(options.out_dir);
    const RunDirectoryState state = options.resume ? RunDirectory::state(options.out_dir) : RunDirectoryState::kNoRun;
    if (state == RunDirectoryState::kComplete) {
      require_same_config(options.out_dir, config);
      out.status = RunStatus::kAlreadyComplete;
      return out;
    }
    if (state == RunDirectoryState::kCheckpointed) {
      restored = RunDirectory::read_checkpoint(options.out_dir, fingerprint);
      directory.emplace(RunDirectory::resume(std::move(lock), options.out_dir, std::move(fingerprint),
                                             s.parameter_count(), restored));
      restore(reps, restored, directory->checkpoint_file(), s.optimizer.algorithm);
    } else {
      // A resume of a run that died before its first checkpoint starts it again.
      if (options.resume) require_same_config(options.out_dir, config);
      directory.emplace(RunDirectory::start(std::move(lock), options.out_dir, config, std::move(fingerprint),
                                            s.parameter_count(), options.force || options.resume, restored));
    }
  }

  const RunTotals totals{problem, started, restored.wall_s, restored.simulated_steps,
                         options.resume ? restored.resumes + 1 : 0};
  ProgressLine progress(options.progress ? options.progress_stream : nullptr, s.optimizer.budget * s.repetitions,
                        s.repetitions, started);
  SchedulerOptions scheduling;
  scheduling.checkpoint_every = options.checkpoint_every;
  scheduling.stop_after = options.stop_after;
  scheduling.interrupt = options.interrupt;
  const std::filesystem::path stop_file = std::filesystem::path(options.out_dir) / kStopFileName;
  if (writing && options.stop_file) scheduling.stop_file = stop_file.string();
  RepetitionScheduler scheduler(s, batch, std::move(reps), std::move(restored.repetitions),
                                directory ? &*directory : nullptr, progress, totals, scheduling);
  out.status = scheduler.run();
  out.session_evaluations = scheduler.session_evaluations();
  out.checkpoint_file = directory ? directory->checkpoint_file() : std::string();
  if (out.status != RunStatus::kComplete) {
    if (out.status == RunStatus::kInterrupted && options.interrupt) out.interrupt_signal = options.interrupt->load();
    // Honoured: the next session must not stop at once.
    std::error_code error;
    if (out.status == RunStatus::kStopRequested && !std::filesystem::remove(stop_file, error) && error)
      throw std::runtime_error(stop_file.string() + ": cannot remove the stop file after honouring it: " +
                               error.message());
    return out;
  }

  for (const auto& r : scheduler.repetitions()) {
    RepetitionResult result;
    result.rep = r.rep;
    result.seed = r.seed;
    result.optimizer = r.optimizer->result();
    result.wall_s = scheduler.wall_s(r.rep);
    // Every registered method returns an evaluated best within any budget it
    // accepts; one that does not is named here instead of failing later in
    // the priority profile of an empty vector.
    if (result.optimizer.x_best.size() != s.parameter_count())
      throw ScenarioError(s.optimizer.algorithm + " returned no evaluated best within a budget of " +
                          std::to_string(s.optimizer.budget) + " evaluations");
    const LogTracker& t = r.tracker;
    result.unsafe = {t.evaluations, t.unsafe_evaluations, t.unsafe_violation, t.rollouts, t.unsafe_rollouts};
    out.unsafe += result.unsafe;
    out.evaluations += result.optimizer.evaluations;
    out.objective_evaluations += result.optimizer.objective_evaluations;
    out.repetitions.push_back(std::move(result));
  }
  out.best_rep = best_repetition(out.repetitions);
  out.best_params = out.repetitions[static_cast<std::size_t>(out.best_rep)].optimizer.x_best;
  // The violations of each repetition's best come from a full rollout (the
  // optimizer may only have seen the constraints up to the first violation);
  // the next rollout is the recorded one of the reported best; with K > 1
  // the best's K rollouts follow, recorded for the report's bands (rollout 0
  // again, so that robust_rollouts.csv is K rollouts simulated alike).
  const std::size_t count = out.repetitions.size();
  const std::size_t k_count = problem.rollouts() > 1 ? static_cast<std::size_t>(problem.rollouts()) : 0;
  std::vector<RolloutResult> full(count + 1 + k_count);
  auto rollout = [&](std::size_t i) {
    if (i < count)
      full[i] = problem.rollout(out.repetitions[i].optimizer.x_best, {});
    else if (i == count)
      full[i] = problem.rollout(out.best_params, {false, options.record_stride});
    else
      full[i] = problem.rollout(static_cast<int>(i - count - 1), out.best_params, {false, options.record_stride});
  };
  optimize::ForkJoin edges;
  batch.execute(edges.task([&] { tbb::parallel_for(std::size_t{0}, full.size(), edges.task(rollout)); }));
  edges.join();
  out.best_rollouts.assign(std::make_move_iterator(full.begin() + static_cast<std::ptrdiff_t>(count + 1)),
                           std::make_move_iterator(full.end()));
  for (std::size_t i = 0; i < count; ++i) {
    out.repetitions[i].violations = full[i].violated_count();
    out.repetitions[i].best_fitness = full[i].fitness;
  }
  out.best = std::move(full[count]);
  out.simulated_steps = totals.simulated_steps();
  out.wall_s = totals.wall_s();
  out.json = result_json(model, out, options.version,
                         {batch.threads(), batch.concurrency() - batch.threads(), totals.resumes});
  if (directory) {
    const TimeSeries robust = k_count > 0 ? stacked_rollouts(out.best_rollouts) : TimeSeries{};
    directory->write_result(out.json, out.best.series, k_count > 0 ? &robust : nullptr);
  }
  return out;
}

optimize::OptimizerSettings optimizer_settings(const Scenario& s, int constraint_count) {
  optimize::OptimizerSettings settings;
  settings.bounds = s.bounds();
  settings.x0 = s.optimizer.start;
  settings.initial_step = s.optimizer.exploration * settings.bounds.width();
  settings.constraint_count = constraint_count;
  settings.max_evaluations = s.optimizer.budget;
  settings.options = s.optimizer.options;
  return settings;
}

}  // namespace safeprio::engine
