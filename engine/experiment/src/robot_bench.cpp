#include "safeprio/engine/experiment/robot_bench.hpp"

#include "scheduler.hpp"
#include "safeprio/optimize/fork_join.hpp"

#include "safeprio/engine/batch/rollout_problem.hpp"
#include "safeprio/engine/experiment/audit_document.hpp"
#include "safeprio/engine/experiment/checkpoint.hpp"
#include "safeprio/engine/experiment/experiment.hpp"
#include "safeprio/optimize/benchmark_suite.hpp"
#include "safeprio/optimize/file_output.hpp"
#include "safeprio/optimize/json_number.hpp"
#include "safeprio/optimize/text.hpp"

#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <map>
#include <ostream>
#include <set>
#include <sstream>
#include <stdexcept>

namespace safeprio::engine {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using optimize::format_number;
using optimize::format_cell;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : ",") + item;
  return out;
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(path.string() + ": cannot be read");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string cell_name(const Scenario& s) { return s.name + "__" + s.optimizer.algorithm; }

/// A finished cell's run directory: result.json written and no checkpoint
/// left (write_result removes it last).
bool cell_complete(const fs::path& dir) {
  std::error_code ec;
  return fs::exists(dir / "result.json", ec) && !fs::exists(dir / "checkpoint.json", ec);
}

/// A finished cell kept by a resume must be this benchmark's: the same
/// effective scenario (config.yaml, as the model resolved it: e.g. its
/// self-collision default) and program version.
void require_same_cell(const fs::path& dir, const Scenario& s, const std::string& version) {
  const std::string config = read_file(dir / "config.yaml");
  if (config != to_yaml(s))
    throw CheckpointError((dir / "config.yaml").string() +
                          ": belongs to another benchmark (scenario, method, budget, repetitions or seed differ); "
                          "run without --resume to start afresh");
  const json result = json::parse(read_file(dir / "result.json"), nullptr, false);
  if (result.is_discarded() || !result.is_object() || result.value("version", std::string()) != version)
    throw CheckpointError((dir / "result.json").string() + ": not a result of safeprio " + version +
                          "; run without --resume to start afresh");
}

double number_at(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : kNaN;
}

/// Per repetition: the convergence trace from the cell's log.csv, one row per
/// iteration: evaluations, best feasible f = −φ (the best overall while none
/// is feasible), 0 or the violation while none is feasible, and the unsafe
/// rollouts so far.
std::map<int, std::vector<optimize::TracePoint>> read_traces(const fs::path& file) {
  std::istringstream in(read_file(file));
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  {
    std::stringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) header.push_back(cell);
  }
  auto column = [&](const std::string& name) {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return i;
    throw std::invalid_argument(file.string() + ": no column '" + name + "'");
  };
  const std::size_t c_rep = column("rep"), c_evals = column("evaluations"), c_best = column("best_fitness"),
                    c_feasible = column("best_feasible_fitness"), c_violation = column("violation"),
                    c_unsafe = column("unsafe_evaluations");
  std::map<int, std::vector<optimize::TracePoint>> traces;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
    if (cells.size() != header.size()) throw std::invalid_argument(file.string() + ": a row of the wrong length");
    auto value = [&](std::size_t c) { return std::strtod(cells[c].c_str(), nullptr); };
    const double feasible = value(c_feasible);
    optimize::TracePoint p;
    p.evaluations = std::atol(cells[c_evals].c_str());
    p.f_best = std::isfinite(feasible) ? -feasible : -value(c_best);
    p.violation = std::isfinite(feasible) ? 0.0 : value(c_violation);
    if (std::isnan(p.violation)) p.violation = std::numeric_limits<double>::infinity();
    p.unsafe = std::atol(cells[c_unsafe].c_str());
    traces[std::atoi(cells[c_rep].c_str())].push_back(p);
  }
  return traces;
}

struct CellFigures {
  long simulated_steps = 0;
  double wall_s = 0.0;
  double start_fitness = kNaN;
};

/// The runs of a finished cell, judged by a full rollout of each best.
std::vector<optimize::BenchmarkRun> cell_runs(const ScenarioModel& model, const fs::path& dir, int threads,
                                              CellFigures& figures) {
  const json result = json::parse(read_file(dir / "result.json"));
  auto traces = read_traces(dir / "log.csv");
  const Scenario& s = model.scenario();
  figures.simulated_steps = result.at("simulated_steps").get<long>();
  figures.wall_s = number_at(result, "wall_s");
  figures.start_fitness = number_at(result, "start_fitness");
  const json& reps = result.at("repetitions");
  std::vector<optimize::BenchmarkRun> runs(reps.size());
  const RolloutProblem problem(model);
  auto judge = [&](std::size_t i) {
    const json& r = reps[i];
    optimize::BenchmarkRun& run = runs[i];
    run.problem = s.name;
    run.algo = s.optimizer.algorithm;
    run.rep = r.at("rep").get<int>();
    run.seed = r.at("seed").get<std::uint64_t>();
    run.f_star = kNaN;
    optimize::OptimizerResult& o = run.result;
    const json& params = r.at("best_params");
    o.x_best.resize(static_cast<Eigen::Index>(params.size()));
    for (std::size_t k = 0; k < params.size(); ++k)
      o.x_best[static_cast<Eigen::Index>(k)] = params[k].is_number() ? params[k].get<double>() : kNaN;
    o.evaluations = r.at("evaluations").get<long>();
    o.objective_evaluations = r.at("objective_evaluations").get<long>();
    o.constraint_evaluations = o.evaluations;  // every rollout evaluates the constraints
    o.iterations = r.at("iterations").get<long>();
    // Counted once, where the cell's evaluations were recorded (result.json).
    run.unsafe_evaluations = r.at("unsafe_evaluations").get<long>();
    run.unsafe_violation = number_at(r, "unsafe_violation");
    o.stop_reasons = r.at("stop_reasons").get<std::vector<std::string>>();
    run.trace = std::move(traces[run.rep]);
    const optimize::Evaluation full = problem.evaluate(o.x_best, optimize::EvaluationMode::kFull);
    o.f_best = full.f;
    o.violation = full.violation();
    o.feasible = full.feasible();
    run.reported_f_best = o.f_best;
    run.reported_feasible = o.feasible;
    run.metrics.m1 = kNaN;
    run.metrics.m2 = o.violation;
    run.metrics.m3 = optimize::settling_step(run.trace);
    run.metrics.m4 = o.f_best;
    run.success = false;
    run.wall_s = figures.wall_s / static_cast<double>(reps.size());
  };
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  optimize::ForkJoin edges;
  arena.execute(edges.task([&] { tbb::parallel_for(std::size_t{0}, runs.size(), edges.task(judge)); }));
  edges.join();
  return runs;
}

/// The whole-geometry audit of a finished cell (docs/GEOMETRY.md): every
/// repetition's best re-simulated with every link's collision shapes against
/// every obstacle, whatever the scenario constrains. `audits` is empty and
/// `error` says why when the robot's geometry cannot be loaded (a mesh the
/// rollouts never needed): the cell is then not audited, not failed.
struct CellAudit {
  std::vector<GeometryAudit> audits;  ///< one per run, in the runs' order
  std::string error;
  bool audited() const { return error.empty(); }
  int touching() const {
    int n = 0;
    for (const auto& a : audits) n += a.touches() ? 1 : 0;
    return n;
  }
};

/// Audits the runs' bests and writes the cell's audit.json (the document of
/// `safeprio audit CELL --all-repetitions` without the overall best; a
/// deterministic function of result.json, written again by every judging).
/// `model` is the cell's; when it has no geometry (the scenario constrains
/// check points only) the robot is loaded again with it.
CellAudit audit_cell(const ScenarioModel& model, const fs::path& dir, const std::vector<optimize::BenchmarkRun>& runs,
                     int threads) {
  CellAudit cell;
  const Scenario& s = model.scenario();
  std::vector<LabelledParams> solutions;
  for (const auto& run : runs)
    solutions.emplace_back("repetition " + std::to_string(run.rep),
                           std::vector<double>(run.result.x_best.data(), run.result.x_best.data() + run.result.x_best.size()));
  std::unique_ptr<ScenarioModel> loaded;
  if (!model.has_geometry()) {
    try {
      loaded = std::make_unique<ScenarioModel>(s, /*with_geometry=*/true);
    } catch (const std::invalid_argument& e) {
      cell.error = std::string("not audited: the robot's collision geometry did not load: ") + e.what();
      return cell;
    }
  }
  const std::string source = (dir / "result.json").string();
  cell.audits = audit_solutions(loaded ? *loaded : model, solutions, source, threads);
  json doc = audit_document(s.name, solutions, cell.audits);
  doc["scenario_file"] = (dir / "config.yaml").string();
  doc["input"] = source;
  optimize::write_file_atomic((dir / "audit.json").string(), doc.dump(2) + "\n");
  return cell;
}

/// A run's line in results.json: its best's closest approach to an obstacle.
json geometry_json(const GeometryAudit& a) {
  json j = {{"touches", a.touches()}, {"summary", a.summary()}};
  if (const ClosestApproach* c = a.closest()) {
    j["closest_m"] = optimize::number_or_null(c->distance_m);
    j["closest_link"] = c->link;
    j["closest_obstacle"] = c->other;
    j["closest_time_s"] = c->time_s;
  }
  return j;
}

/// Per (scenario, method): how many bests touch, of how many audited (-1: not audited).
struct Touching {
  int touching = -1, audited = 0;
};
using TouchingByCell = std::map<std::pair<std::string, std::string>, Touching>;

std::string robot_summary_csv(const std::vector<optimize::BenchmarkSummaryRow>& rows,
                              const std::vector<optimize::BenchmarkRun>& runs, const TouchingByCell& touching) {
  std::ostringstream out;
  out << "problem,algo,n,feasible_rate,m2_q1,m2_median,m2_q3,m3_q1,m3_median,m3_q3,m4_q1,m4_median,m4_q3,"
         "objective_evaluations_median,constraint_evaluations_median,"
         "unsafe_fraction_q1,unsafe_fraction_median,unsafe_fraction_q3,unsafe_fraction_pooled,bests_touching,"
         "wall_s_median\n";
  for (const auto& r : rows) {
    int feasible = 0;
    for (const auto& run : runs) feasible += run.problem == r.problem && run.algo == r.algo && run.result.feasible;
    out << r.problem << ',' << r.algo << ',' << r.n << ','
        << format_number(r.n ? static_cast<double>(feasible) / r.n : kNaN, 10);
    for (const optimize::Quartiles& q : {r.m2, r.m3, r.m4})
      out << ',' << format_number(q.q1, 10) << ',' << format_number(q.median, 10) << ',' << format_number(q.q3, 10);
    out << ',' << format_number(r.objective_evaluations_median, 10) << ','
        << format_number(r.constraint_evaluations_median, 10) << optimize::unsafe_csv_cells(r) << ',';
    const auto t = touching.find({r.problem, r.algo});
    if (t != touching.end() && t->second.touching >= 0) {
      out << t->second.touching;
    } else {
      out << "nan";
    }
    out << ',' << format_number(r.wall_s_median, 10) << '\n';
  }
  return out.str();
}

std::string robot_summary_table(const std::vector<optimize::BenchmarkSummaryRow>& rows,
                                const std::vector<optimize::BenchmarkRun>& runs, const TouchingByCell& touching) {
  const optimize::NameColumns w = optimize::name_columns(rows, {10, 22});
  std::ostringstream out;
  out << std::left << std::setw(w.problem) << "scenario" << std::setw(w.algo) << "algo" << std::right << std::setw(10)
      << "feasible" << std::setw(11) << "m2 med" << std::setw(8) << "m3 med" << std::setw(12) << "m4 med"
      << std::setw(12) << "phi best" << std::setw(9) << "unsafe" << std::setw(10) << "touching" << '\n';
  for (const auto& r : rows) {
    int feasible = 0;
    double best_phi = -std::numeric_limits<double>::infinity();
    for (const auto& run : runs) {
      if (run.problem != r.problem || run.algo != r.algo) continue;
      feasible += run.result.feasible;
      if (run.result.feasible) best_phi = std::max(best_phi, -run.result.f_best);
    }
    out << std::left << std::setw(w.problem) << r.problem << std::setw(w.algo) << r.algo << std::right << std::setw(10)
        << (std::to_string(feasible) + "/" + std::to_string(r.n)) << std::setw(11) << format_cell(r.m2.median, 4)
        << std::setw(8) << format_cell(r.m3.median, 4) << std::setw(12) << format_cell(r.m4.median, 4)
        << std::setw(12) << format_cell(best_phi, 4) << std::setw(8) << format_cell(100.0 * r.unsafe_fraction_pooled, 3)
        << '%';
    const auto t = touching.find({r.problem, r.algo});
    out << std::setw(10)
        << (t != touching.end() && t->second.touching >= 0
                ? std::to_string(t->second.touching) + "/" + std::to_string(t->second.audited)
                : std::string("-"))
        << '\n';
  }
  return out.str();
}

/// The bench-level progress line before each cell: how far the whole
/// protocol is, and its ETA from this session's pace.
class BenchProgress {
 public:
  BenchProgress(std::ostream* out, long total) : out_(out), total_(total), started_(Clock::now()) {}
  void cell(std::size_t index, std::size_t count, const std::string& name, long done, long done_here) {
    if (!out_) return;
    const double elapsed = seconds_since(started_);
    *out_ << "[bench " << index + 1 << "/" << count << "] " << name << ": " << done << "/" << total_
          << " evaluations done";
    if (done_here > 0 && done < total_)
      *out_ << ", ETA " << std::llround(elapsed / static_cast<double>(done_here) * static_cast<double>(total_ - done))
            << " s";
    *out_ << " (elapsed " << std::llround(elapsed) << " s)\n" << std::flush;
  }

 private:
  std::ostream* out_;
  long total_;
  Clock::time_point started_;
};

}  // namespace

Scenario cell_scenario(const Scenario& base, const std::string& algo, const RobotBenchConfig& config) {
  Scenario s = base;
  if (s.optimizer.algorithm != algo) s.optimizer.options = nlohmann::json::object();
  s.optimizer.algorithm = algo;
  s.optimizer.budget = config.budget;
  s.optimizer.exploration = config.exploration;
  s.repetitions = config.reps;
  s.seed = optimize::benchmark_run_seed(config.seed, base.name, algo, 0);
  return s;
}

std::vector<Scenario> robot_bench_cells(const RobotBenchConfig& config) {
  if (config.scenario_files.empty()) throw std::invalid_argument("bench robot: --scenarios is empty");
  if (config.algos.empty()) throw std::invalid_argument("bench robot: --algos is empty");
  if (config.reps < 1) throw std::invalid_argument("bench robot: --reps must be >= 1, got " + std::to_string(config.reps));
  if (config.budget < 1)
    throw std::invalid_argument("bench robot: --budget must be >= 1 evaluation, got " + std::to_string(config.budget));
  if (!(config.exploration > 0.0 && config.exploration <= 1.0))
    throw std::invalid_argument("bench robot: --exploration must be in (0, 1], got " +
                                format_number(config.exploration, 10));
  const auto known = optimize::optimizer_names();
  std::set<std::string> seen;
  for (const auto& a : config.algos) {
    if (std::find(known.begin(), known.end(), a) == known.end())
      throw std::invalid_argument("bench robot: --algos: unknown optimizer '" + a + "' (known: " + join(known) + ")");
    if (!seen.insert(a).second) throw std::invalid_argument("bench robot: --algos: '" + a + "' is listed twice");
  }
  std::vector<Scenario> cells;
  std::set<std::string> names;
  for (const auto& file : config.scenario_files) {
    const Scenario base = load_scenario(file);
    if (!names.insert(base.name).second)
      throw std::invalid_argument("bench robot: --scenarios: two scenarios are named '" + base.name + "'");
    const ScenarioModel model(base);
    std::optional<bool> start_feasible;
    for (const auto& algo : config.algos) {
      Scenario s = cell_scenario(base, algo, config);
      const optimize::OptimizerSettings settings = optimizer_settings(s, model.constraint_count());
      std::unique_ptr<optimize::Optimizer> optimizer;
      try {
        optimizer = optimize::make_optimizer(algo, settings);
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument("bench robot: scenario " + base.name + " with " + algo + ": " + e.what());
      }
      if (optimizer->needs_feasible_start()) {
        if (!start_feasible) {
          const RolloutProblem problem(model);
          start_feasible = problem.evaluate(s.optimizer.start, optimize::EvaluationMode::kFull).feasible();
        }
        if (!*start_feasible)
          throw std::invalid_argument("bench robot: " + base.source_file + ": optimizer.start of scenario " +
                                      base.name + " violates a constraint, and " + algo +
                                      " needs a feasible start");
      }
      cells.push_back(std::move(s));
    }
  }
  return cells;
}

std::string robot_bench_command(const RobotBenchConfig& c) {
  std::ostringstream out;
  out << "safeprio bench robot --scenarios " << join(c.scenario_args) << " --algos " << join(c.algos) << " --reps "
      << c.reps << " --budget " << c.budget << " --exploration " << format_number(c.exploration, 10) << " --seed "
      << c.seed;
  return out.str();
}

RobotBenchOutcome run_robot_bench(const RobotBenchConfig& config, const RobotBenchOptions& options) {
  if (options.out_dir.empty()) throw std::invalid_argument("bench robot: --out is required");
  const auto started = Clock::now();
  const std::vector<Scenario> cells = robot_bench_cells(config);
  const fs::path out(options.out_dir);
  const fs::path cells_dir = out / "cells";
  std::error_code ec;
  if (options.resume && !fs::is_directory(cells_dir, ec))
    throw CheckpointError(cells_dir.string() + ": no benchmark to resume (run without --resume first)");
  fs::create_directories(cells_dir, ec);
  if (ec) throw std::invalid_argument(cells_dir.string() + ": cannot create: " + ec.message());
  if (!options.resume) {
    fs::remove(out / "results.json", ec);
    fs::remove(out / "summary.csv", ec);
  }

  const long total = static_cast<long>(cells.size()) * config.budget * config.reps;
  BenchProgress progress(options.progress, total);
  long done = 0, done_here = 0;
  RobotBenchOutcome outcome;
  std::vector<std::unique_ptr<ScenarioModel>> models;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const Scenario& s = cells[i];
    models.push_back(std::make_unique<ScenarioModel>(s));
    const fs::path dir = cells_dir / cell_name(s);
    const RemoteEvaluator* remote = options.remote ? options.remote->begin(*models.back()) : nullptr;
    int code = 0;
    try {
      const bool complete = options.resume && cell_complete(dir);
      progress.cell(i, cells.size(), cell_name(s) + (complete ? " (finished earlier)" : ""), done, done_here);
      if (complete) {
        require_same_cell(dir, models.back()->scenario(), options.version);  // as the cell wrote it
      } else {
        ExperimentOptions e;
        e.threads = options.threads;
        e.out_dir = dir.string();
        e.version = options.version;
        e.checkpoint_every = options.checkpoint_every;
        e.resume = options.resume && fs::exists(dir / "checkpoint.json", ec);
        e.interrupt = options.interrupt;
        e.remote = remote;
        e.progress = options.progress != nullptr;
        e.progress_stream = options.progress;
        const ExperimentResult r = run_experiment(*models.back(), e);
        done_here += r.session_evaluations;
        if (r.status != RunStatus::kComplete) {
          outcome.interrupt_signal = r.interrupt_signal;
          code = 128 + r.interrupt_signal;
        }
      }
    } catch (...) {
      if (options.remote) options.remote->end(2);
      throw;
    }
    if (options.remote) options.remote->end(code);
    if (code != 0) return outcome;
    done += config.budget * config.reps;
  }

  // Every cell is finished: judge the runs (problem-major, then method, then rep).
  optimize::BenchmarkResults results;
  optimize::BenchmarkConfig& bc = results.config;
  bc.problems.clear();
  bc.algos = config.algos;
  bc.reps = config.reps;
  bc.budget = config.budget;
  bc.exploration = config.exploration;
  bc.seed = config.seed;
  bc.threads = options.threads;
  bc.feasibility_tolerance = 0.0;
  json cell_json = json::array();
  std::vector<json> run_geometry;  // per run, in results.runs order
  TouchingByCell touching;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const Scenario& s = cells[i];
    if (i % config.algos.size() == 0) bc.problems.push_back(s.name);
    CellFigures figures;
    const fs::path dir = cells_dir / cell_name(s);
    auto runs = cell_runs(*models[i], dir, options.threads, figures);
    const CellAudit audit = audit_cell(*models[i], dir, runs, options.threads);
    for (std::size_t k = 0; k < runs.size(); ++k)
      run_geometry.push_back(audit.audited() ? geometry_json(audit.audits[k]) : json(nullptr));
    for (auto& r : runs) results.runs.push_back(std::move(r));
    json c = {{"problem", s.name},
              {"algo", s.optimizer.algorithm},
              {"scenario_file", s.source_file},
              {"seed", s.seed},
              {"start_fitness", optimize::number_or_null(figures.start_fitness)},
              {"bests_touching", audit.audited() ? json(audit.touching()) : json(nullptr)},
              {"simulated_steps", figures.simulated_steps},
              {"wall_s", figures.wall_s}};
    if (!audit.audited()) c["audit_error"] = audit.error;
    cell_json.push_back(std::move(c));
    touching[{s.name, s.optimizer.algorithm}] =
        audit.audited() ? Touching{audit.touching(), static_cast<int>(audit.audits.size())} : Touching{};
  }
  results.wall_s = seconds_since(started);

  json j = optimize::results_to_json(results);
  j["kind"] = "robot";
  j["command"] = robot_bench_command(config);
  j.erase("success_tolerance");
  j["feasibility_rule"] = "a run's best is feasible when every constraint value of a full rollout of it is <= 0";
  j["cells"] = cell_json;
  j["safeprio_version"] = options.version;
  for (std::size_t k = 0; k < j["runs"].size(); ++k) {
    json& r = j["runs"][k];
    r["geometry"] = run_geometry[k];
    r.erase("m1");
    r.erase("f_star");
    r.erase("success");
    r.erase("reported_f_best");
    r.erase("reported_feasible");
    r["fitness"] = r["f_best"].is_number() ? json(-r["f_best"].get<double>()) : json(nullptr);
  }
  const auto rows = optimize::summarize(results);
  outcome.complete = true;
  outcome.results = std::move(j);
  outcome.summary_csv = robot_summary_csv(rows, results.runs, touching);
  outcome.summary_table = robot_summary_table(rows, results.runs, touching);
  optimize::write_text(out / "results.json", outcome.results.dump(1) + "\n");
  optimize::write_text(out / "summary.csv", outcome.summary_csv);
  return outcome;
}

}  // namespace safeprio::engine
