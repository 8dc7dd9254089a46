#include "safeprio/engine/experiment.hpp"

#include "safeprio/optimize/random.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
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

// Per-repetition bookkeeping for log.csv and the progress line.
struct Tracker {
  double best_fitness = -std::numeric_limits<double>::infinity();
  double best_feasible = -std::numeric_limits<double>::infinity();
  long evaluations = 0;
  long objective_evaluations = 0;
  long iteration = 0;
};

void write_log_row(std::ostream& log, int rep, int dimension, Tracker& tracker, const optimize::Optimizer& optimizer,
                   const std::vector<optimize::Evaluation>& evaluations) {
  // This iteration's best candidate: the highest fitness among those with an
  // objective, else the least violation.
  int best = -1;
  for (std::size_t i = 0; i < evaluations.size(); ++i) {
    const auto& e = evaluations[i];
    if (best < 0) {
      best = static_cast<int>(i);
      continue;
    }
    const auto& b = evaluations[static_cast<std::size_t>(best)];
    const bool e_has = e.objective_evaluated && std::isfinite(e.f), b_has = b.objective_evaluated && std::isfinite(b.f);
    if ((e_has && !b_has) || (e_has && b_has && e.f < b.f) || (!e_has && !b_has && e.violation() < b.violation()))
      best = static_cast<int>(i);
  }
  for (const auto& e : evaluations) {
    ++tracker.evaluations;
    if (!e.objective_evaluated || !std::isfinite(e.f)) continue;
    ++tracker.objective_evaluations;
    const double phi = fitness_from_objective(e.f);
    tracker.best_fitness = std::max(tracker.best_fitness, phi);
    if (e.feasible()) tracker.best_feasible = std::max(tracker.best_feasible, phi);
  }
  const auto& b = evaluations[static_cast<std::size_t>(best)];
  const double fitness = b.objective_evaluated ? fitness_from_objective(b.f) : kNaN;
  auto finite_or_nan = [](double x) { return std::isfinite(x) ? x : kNaN; };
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
  const BatchEvaluator batch(problem, options.threads);
  const int n = s.parameter_count();

  ExperimentResult out;
  out.start_params = s.optimizer.start;
  out.start = problem.rollout(out.start_params, {});
  const bool needs_feasible_start = s.optimizer.algorithm == "cmaes11-constrained";
  if (needs_feasible_start && !out.start.feasible()) {
    std::string violated;
    for (std::size_t i = 0; i < out.start.constraints.size(); ++i)
      if (!(out.start.constraints[i] <= 0.0))
        violated += (violated.empty() ? "" : ", ") + model.constraint_names()[i];
    throw ScenarioError(s.error_prefix("optimizer.start") + "infeasible start for " + s.optimizer.algorithm +
                        " (it needs a feasible start): " + std::to_string(out.start.violated_count()) +
                        " constraints violated: " + violated + (out.start.status.empty() ? "" : "; " + out.start.status));
  }

  std::ofstream log;
  if (!options.out_dir.empty()) {
    fs::create_directories(options.out_dir);
    write_text(fs::path(options.out_dir) / "config.yaml", to_yaml(s));
    log.open(fs::path(options.out_dir) / "log.csv");
    if (!log) throw std::runtime_error(options.out_dir + "/log.csv: cannot write");
    log << log_header(n) << '\n';
  }

  optimize::OptimizerSettings settings;
  settings.bounds = s.bounds();
  settings.x0 = s.optimizer.start;
  settings.initial_step = s.optimizer.exploration * settings.bounds.width();
  settings.constraint_count = model.constraint_count();
  settings.max_evaluations = s.optimizer.budget;
  settings.options = s.optimizer.options;

  for (int rep = 0; rep < s.repetitions; ++rep) {
    const auto rep_started = Clock::now();
    RepetitionResult r;
    r.rep = rep;
    r.seed = optimize::repetition_seed(s.seed, static_cast<std::uint64_t>(rep));
    settings.seed = r.seed;
    std::unique_ptr<optimize::Optimizer> optimizer;
    try {
      optimizer = optimize::make_optimizer(s.optimizer.algorithm, settings);
    } catch (const std::invalid_argument& e) {
      throw ScenarioError(s.error_prefix("optimizer.algorithm") + e.what());
    }
    const optimize::EvaluationMode mode = optimizer->evaluation_mode();
    Tracker tracker;
    while (optimizer->stop().empty()) {
      const std::vector<Eigen::VectorXd> candidates = optimizer->ask();
      const std::vector<optimize::Evaluation> evaluations = batch.evaluate(candidates, mode);
      try {
        optimizer->tell(candidates, evaluations);
      } catch (const std::invalid_argument& e) {
        throw ScenarioError(s.error_prefix("optimizer.start") + e.what());
      }
      if (log.is_open()) write_log_row(log, rep, n, tracker, *optimizer, evaluations);
      ++tracker.iteration;
      if (options.progress && options.progress_stream) {
        const double elapsed = seconds_since(rep_started);
        const double done = static_cast<double>(tracker.evaluations) / static_cast<double>(s.optimizer.budget);
        const int last_violations = evaluations.back().violated_count();
        *options.progress_stream << "\r[rep " << rep + 1 << "/" << s.repetitions << "] evals " << tracker.evaluations
                                 << "/" << s.optimizer.budget << "  best feasible " << std::setprecision(6)
                                 << (std::isfinite(tracker.best_feasible) ? std::to_string(tracker.best_feasible) : "none")
                                 << "  sigma " << diagnostic(*optimizer, "sigma")
                                 << "  violated " << last_violations << "  ETA "
                                 << std::lround(done > 0 ? elapsed * (1 - done) / done : 0.0) << " s   " << std::flush;
      }
    }
    r.optimizer = optimizer->result();
    r.best_fitness = fitness_from_objective(r.optimizer.f_best);
    r.wall_s = seconds_since(rep_started);
    out.evaluations += r.optimizer.evaluations;
    out.objective_evaluations += r.optimizer.objective_evaluations;
    out.repetitions.push_back(std::move(r));
  }
  if (options.progress && options.progress_stream) *options.progress_stream << '\n';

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
  out.best = problem.rollout(out.best_params, {false, options.record_stride});
  for (auto& r : out.repetitions) {
    // The violations of each repetition's best, from a full rollout (the
    // optimizer may only have seen the constraints up to the first violation).
    const RolloutResult full = problem.rollout(r.optimizer.x_best, {});
    r.violations = full.violated_count();
    r.best_fitness = full.fitness;
  }
  out.simulated_steps = problem.simulated_steps();
  out.wall_s = seconds_since(started);

  nlohmann::json reps = nlohmann::json::array();
  for (const auto& r : out.repetitions)
    reps.push_back({{"rep", r.rep},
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
              {"repetitions", reps},
              {"model", model_json(model)},
              {"wall_s", out.wall_s},
              {"execution", {{"threads", batch.threads()}}}};
  if (!options.out_dir.empty()) {
    write_text(fs::path(options.out_dir) / "result.json", out.json.dump(2) + "\n");
    out.best.series.write_csv((fs::path(options.out_dir) / "best_rollout.csv").string());
  }
  return out;
}

}  // namespace safeprio::engine
