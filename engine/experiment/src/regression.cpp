#include "safeprio/engine/experiment/regression.hpp"

#include "safeprio/engine/batch/rollout_problem.hpp"
#include "safeprio/engine/rollout/geometry_audit.hpp"
#include "safeprio/optimize/file_output.hpp"
#include "safeprio/optimize/json_number.hpp"
#include "safeprio/optimize/text.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

namespace safeprio::engine {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using nlohmann::ordered_json;
using optimize::format_number;
using optimize::number_or_null;

std::string type_of(const json& j) {
  if (j.is_null()) return "null";
  if (j.is_boolean()) return "a boolean";
  if (j.is_number()) return "a number";
  if (j.is_string()) return "a string";
  if (j.is_array()) return "an array";
  return "an object";
}

// Field access on one baseline file with "FILE: KEY: expected …" messages.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw BaselineError(file_ + ": " + (key.empty() ? std::string("(top level)") : key) + ": " + what);
  }

  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

  void check_keys(const json& object, const std::string& path, const std::vector<std::string>& allowed) const {
    if (!object.is_object()) fail(path, "expected an object, got " + type_of(object));
    for (const auto& item : object.items()) {
      const std::string& key = item.key();
      if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
      std::string best, all;
      int best_distance = std::numeric_limits<int>::max();
      for (const auto& candidate : allowed) {
        const int d = edit_distance(key, candidate);
        if (d < best_distance) best_distance = d, best = candidate;
        all += (all.empty() ? "" : ", ") + candidate;
      }
      std::string message = "unknown key";
      if (!best.empty() && best_distance <= std::max<int>(2, static_cast<int>(key.size()) / 3))
        message += " (did you mean '" + best + "'?)";
      fail(join(path, key), message + "; valid keys here: " + all);
    }
  }

  const json& require(const json& object, const std::string& path, const std::string& key) const {
    const auto it = object.find(key);
    if (it == object.end()) fail(join(path, key), "missing required key");
    return *it;
  }

  const json& object(const json& parent, const std::string& path, const std::string& key) const {
    const json& j = require(parent, path, key);
    if (!j.is_object()) fail(join(path, key), "expected an object, got " + type_of(j));
    return j;
  }

  std::string string(const json& parent, const std::string& path, const std::string& key) const {
    const json& j = require(parent, path, key);
    if (!j.is_string()) fail(join(path, key), "expected a string, got " + type_of(j));
    return j.get<std::string>();
  }

  double finite(const json& parent, const std::string& path, const std::string& key) const {
    const json& j = require(parent, path, key);
    if (!j.is_number() || !std::isfinite(j.get<double>()))
      fail(join(path, key), "expected a finite number, got " + (j.is_number() ? j.dump() : type_of(j)));
    return j.get<double>();
  }

  double non_negative(const json& parent, const std::string& path, const std::string& key) const {
    const double x = finite(parent, path, key);
    if (x < 0.0) fail(join(path, key), "expected a number ≥ 0, got " + json(x).dump());
    return x;
  }

  std::int64_t integer(const json& parent, const std::string& path, const std::string& key, std::int64_t min,
                       std::int64_t max = std::numeric_limits<int>::max()) const {
    const json& j = require(parent, path, key);
    if (!j.is_number_integer()) fail(join(path, key), "expected an integer, got " + (j.is_number() ? j.dump() : type_of(j)));
    if (j.is_number_unsigned() && j.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
      fail(join(path, key), "integer out of range: " + j.dump());
    const auto value = j.get<std::int64_t>();
    if (value < min || value > max)
      fail(join(path, key), "expected an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "], got " + j.dump());
    return value;
  }

  // Seeds are 64-bit unsigned (scenario.seed).
  std::uint64_t seed(const json& parent, const std::string& path, const std::string& key) const {
    const json& j = require(parent, path, key);
    if (!j.is_number_unsigned())
      fail(join(path, key), "expected an integer ≥ 0, got " + (j.is_number() ? j.dump() : type_of(j)));
    return j.get<std::uint64_t>();
  }

  bool boolean(const json& parent, const std::string& path, const std::string& key) const {
    const json& j = require(parent, path, key);
    if (!j.is_boolean()) fail(join(path, key), "expected true or false, got " + (j.is_number() ? j.dump() : type_of(j)));
    return j.get<bool>();
  }

  std::vector<double> numbers(const json& parent, const std::string& path, const std::string& key) const {
    const json& j = require(parent, path, key);
    if (!j.is_array()) fail(join(path, key), "expected an array of numbers, got " + type_of(j));
    std::vector<double> values;
    values.reserve(j.size());
    for (std::size_t i = 0; i < j.size(); ++i) {
      if (!j[i].is_number() || !std::isfinite(j[i].get<double>()))
        fail(join(path, key) + "[" + std::to_string(i) + "]", "expected a finite number, got " + type_of(j[i]));
      values.push_back(j[i].get<double>());
    }
    return values;
  }

 private:
  std::string file_;
};

int count_violated(const std::vector<double>& g) {
  return static_cast<int>(std::count_if(g.begin(), g.end(), [](double v) { return v > 0.0; }));
}

std::vector<double> to_vector(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

// How the scenario is stored in a baseline: relative to the baseline's
// folder, so that a checkout can move without editing its baselines.
std::string relative_to_file(const std::string& scenario_file, const std::string& file) {
  const fs::path scenario = fs::absolute(scenario_file).lexically_normal();
  const fs::path folder = fs::absolute(file).parent_path().lexically_normal();
  // Files that share no folder below the root (e.g. /tmp and /home) are
  // not part of one checkout: the absolute path says more.
  const auto top = [](const fs::path& p) { return std::next(p.begin()) == p.end() ? fs::path() : *std::next(p.begin()); };
  if (top(scenario) != top(folder)) return scenario.string();
  const fs::path relative = scenario.lexically_relative(folder);
  return relative.empty() ? scenario.string() : relative.generic_string();
}

}  // namespace

std::string utc_now_iso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

std::string Baseline::scenario_path() const {
  const fs::path path(scenario);
  if (path.is_absolute()) return path.string();
  return (fs::path(file).parent_path() / path).lexically_normal().string();
}

Baseline baseline_from_json(const json& j, const std::string& file) {
  const Reader r(file);
  r.check_keys(j, "", {"format", "format_version", "kind", "scenario", "note", "run", "solution", "provenance",
                       "tolerances"});
  if (r.string(j, "", "format") != kBaselineFormat)
    r.fail("format", std::string("expected \"") + kBaselineFormat + "\", got " + j["format"].dump());
  if (r.integer(j, "", "format_version", 0) != kBaselineFormatVersion)
    r.fail("format_version", "expected " + std::to_string(kBaselineFormatVersion) + " (this program's), got " +
                                 j["format_version"].dump());

  Baseline b;
  b.file = file;
  const std::string kind = r.string(j, "", "kind");
  if (kind == "optimization")
    b.kind = BaselineKind::kOptimization;
  else if (kind == "replay")
    b.kind = BaselineKind::kReplay;
  else
    r.fail("kind", "expected \"optimization\" or \"replay\", got \"" + kind + "\"");
  const bool optimization = b.kind == BaselineKind::kOptimization;
  b.scenario = r.string(j, "", "scenario");
  if (b.scenario.empty()) r.fail("scenario", "expected a scenario file path, got an empty string");
  if (j.contains("note")) b.note = r.string(j, "", "note");

  if (optimization) {
    const json& run = r.object(j, "", "run");
    r.check_keys(run, "run", {"algorithm", "seed", "budget", "repetitions"});
    b.algorithm = r.string(run, "run", "algorithm");
    b.seed = r.seed(run, "run", "seed");
    b.budget = static_cast<long>(r.integer(run, "run", "budget", 1));
    b.repetitions = static_cast<int>(r.integer(run, "run", "repetitions", 1));
  } else if (j.contains("run")) {
    r.fail("run", "only an optimization baseline has run settings (kind is \"replay\")");
  }

  const json& solution = r.object(j, "", "solution");
  r.check_keys(solution, "solution", {"params", "fitness", "constraints", "violations", "evaluations"});
  b.params = r.numbers(solution, "solution", "params");
  if (b.params.empty()) r.fail("solution.params", "expected at least one parameter");
  b.fitness = r.finite(solution, "solution", "fitness");
  b.constraints = r.numbers(solution, "solution", "constraints");
  b.violations = static_cast<int>(r.integer(solution, "solution", "violations", 0));
  if (b.violations != count_violated(b.constraints))
    r.fail("solution.violations", std::to_string(b.violations) + " does not match the " +
                                      std::to_string(count_violated(b.constraints)) +
                                      " constraint values > 0 in solution.constraints");
  b.evaluations = static_cast<long>(r.integer(solution, "solution", "evaluations", 0));

  const json& provenance = r.object(j, "", "provenance");
  r.check_keys(provenance, "provenance", {"version", "commit", "date"});
  b.provenance = {r.string(provenance, "provenance", "version"), r.string(provenance, "provenance", "commit"),
                  r.string(provenance, "provenance", "date")};

  const json& tolerances = r.object(j, "", "tolerances");
  if (optimization) {
    r.check_keys(tolerances, "tolerances",
                 {"replay_rel_tol", "fitness_drop_tol", "max_unsafe_fraction", "clear_geometry"});
    b.tolerances.fitness_drop_tol = r.non_negative(tolerances, "tolerances", "fitness_drop_tol");
    if (tolerances.contains("max_unsafe_fraction")) {
      const double bound = r.non_negative(tolerances, "tolerances", "max_unsafe_fraction");
      if (bound > 1.0)
        r.fail("tolerances.max_unsafe_fraction", "expected a fraction in [0, 1], got " + json(bound).dump());
      b.tolerances.max_unsafe_fraction = bound;
    }
  } else {
    r.check_keys(tolerances, "tolerances", {"replay_rel_tol", "clear_geometry"});
  }
  b.tolerances.replay_rel_tol = r.non_negative(tolerances, "tolerances", "replay_rel_tol");
  if (tolerances.contains("clear_geometry"))
    b.tolerances.clear_geometry = r.boolean(tolerances, "tolerances", "clear_geometry");
  return b;
}

Baseline read_baseline(const std::string& path) {
  std::error_code error;
  if (!fs::is_regular_file(path, error))
    throw BaselineError(path + ": cannot open baseline file (" + (error ? error.message() : "no such file") + ")");
  // Far above any real baseline (the bundled ones are below 3 kB; 100000
  // parameters with their constraints are about 4 MB): a wrong file is
  // refused before the JSON parser builds it.
  constexpr std::uintmax_t kMostBaselineBytes = 16u << 20;
  if (const std::uintmax_t size = fs::file_size(path, error); !error && size > kMostBaselineBytes)
    throw BaselineError(path + ": " + std::to_string(size) + " bytes; a baseline file may have at most " +
                        std::to_string(kMostBaselineBytes) + " bytes");
  std::ifstream in(path);
  if (!in) throw BaselineError(path + ": cannot open baseline file");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    throw BaselineError(path + ": not valid JSON: " + e.what());
  }
  return baseline_from_json(j, path);
}

ordered_json to_json(const Baseline& b) {
  const bool optimization = b.kind == BaselineKind::kOptimization;
  ordered_json j = {{"format", kBaselineFormat},
            {"format_version", kBaselineFormatVersion},
            {"kind", optimization ? "optimization" : "replay"},
            {"scenario", b.scenario}};
  if (!b.note.empty()) j["note"] = b.note;
  if (optimization)
    j["run"] = {{"algorithm", b.algorithm}, {"seed", b.seed}, {"budget", b.budget}, {"repetitions", b.repetitions}};
  j["solution"] = {{"params", b.params},
                   {"fitness", number_or_null(b.fitness)},
                   {"constraints", b.constraints},
                   {"violations", b.violations},
                   {"evaluations", b.evaluations}};
  j["provenance"] = {{"version", b.provenance.version}, {"commit", b.provenance.commit}, {"date", b.provenance.date}};
  j["tolerances"] = {{"replay_rel_tol", b.tolerances.replay_rel_tol}};
  if (optimization) j["tolerances"]["fitness_drop_tol"] = b.tolerances.fitness_drop_tol;
  if (optimization && b.tolerances.max_unsafe_fraction)
    j["tolerances"]["max_unsafe_fraction"] = *b.tolerances.max_unsafe_fraction;
  if (b.tolerances.clear_geometry) j["tolerances"]["clear_geometry"] = true;
  return j;
}

void write_baseline(const Baseline& baseline) {
  // Through a temporary file, so that a failed write never leaves half a baseline.
  const fs::path path(baseline.file);
  if (path.has_parent_path()) fs::create_directories(path.parent_path());
  optimize::write_file_atomic(path, to_json(baseline).dump(2) + "\n", optimize::Durability::kSync);
}

ScenarioModel load_baseline_scenario(const Baseline& b) {
  const Reader r(b.file);
  const std::string path = b.scenario_path();
  std::error_code error;
  if (!fs::is_regular_file(path, error)) r.fail("scenario", "no such scenario file '" + path + "'");
  Scenario s;
  try {
    s = load_scenario(path);
  } catch (const std::invalid_argument& e) {
    r.fail("scenario", std::string("the scenario does not load: ") + e.what());
  }
  if (b.kind == BaselineKind::kOptimization) {
    const auto names = optimize::optimizer_names();
    if (std::find(names.begin(), names.end(), b.algorithm) == names.end()) {
      std::string known;
      for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
      r.fail("run.algorithm", "unknown optimizer '" + b.algorithm + "'; known: " + known);
    }
    s.optimizer.algorithm = b.algorithm;
    s.seed = b.seed;
    s.optimizer.budget = b.budget;
    s.repetitions = b.repetitions;
  }
  std::optional<ScenarioModel> model;
  try {
    model.emplace(std::move(s));
  } catch (const std::invalid_argument& e) {
    r.fail("scenario", std::string("the scenario does not fit its robot: ") + e.what());
  }
  const int n = model->scenario().parameter_count();
  if (static_cast<int>(b.params.size()) != n)
    r.fail("solution.params", "expected " + std::to_string(n) + " values for " + path + ", got " +
                                  std::to_string(b.params.size()));
  const Eigen::Map<const Eigen::VectorXd> params(b.params.data(), n);
  if (!model->scenario().bounds().contains(params))
    r.fail("solution.params", "outside the scenario's search box [" +
                                  format_number(model->scenario().priorities.lower, 6) + ", " +
                                  format_number(model->scenario().priorities.upper, 6) + "]");
  if (static_cast<int>(b.constraints.size()) != model->constraint_count())
    r.fail("solution.constraints", "expected " + std::to_string(model->constraint_count()) + " values for " + path +
                                       ", got " + std::to_string(b.constraints.size()));
  return std::move(*model);
}

Baseline baseline_from_result(const json& result, const std::string& result_label, const std::string& scenario_file,
                              const std::string& file, const Provenance& provenance,
                              const BaselineTolerances& tolerances) {
  const Reader r(result_label);
  if (!result.is_object()) r.fail("", "expected a result.json object");
  Baseline b;
  b.file = file;
  b.scenario = relative_to_file(scenario_file, file);
  b.kind = BaselineKind::kOptimization;
  b.algorithm = r.string(result, "", "algo");
  b.seed = r.seed(result, "", "seed");
  b.budget = static_cast<long>(r.integer(result, "", "budget", 1));
  const json& reps = r.require(result, "", "repetitions");
  if (!reps.is_array() || reps.empty()) r.fail("repetitions", "expected a non-empty array");
  b.repetitions = static_cast<int>(reps.size());
  b.params = r.numbers(result, "", "best_params");
  b.fitness = r.finite(result, "", "best_fitness");
  b.constraints = r.numbers(result, "", "constraints");
  b.violations = count_violated(b.constraints);
  if (b.violations != 0)
    r.fail("constraints", "the run's best violates " + std::to_string(b.violations) +
                              " constraints; a baseline stores only a safe solution");
  b.evaluations = static_cast<long>(r.integer(result, "", "evaluations", 0));
  b.provenance = provenance;
  b.tolerances = tolerances;
  return b;
}

Baseline baseline_from_start(const std::string& scenario_file, const std::string& file, const Provenance& provenance,
                             const BaselineTolerances& tolerances) {
  Baseline b;
  b.file = file;
  b.scenario = relative_to_file(scenario_file, file);
  b.kind = BaselineKind::kReplay;
  auto model = std::make_shared<const ScenarioModel>(load_scenario(scenario_file));
  const Eigen::VectorXd& start = model->scenario().optimizer.start;
  if (start.size() == 0)
    throw BaselineError(model->scenario().error_prefix("optimizer.start") + "no start point to store");
  const RolloutResult rollout = RolloutProblem(*model).rollout(start, {});
  if (!std::isfinite(rollout.fitness))
    throw BaselineError(model->scenario().error_prefix("optimizer.start") + "the start's rollout has no finite fitness (" +
                        rollout.status + ")");
  b.params = to_vector(start);
  b.fitness = rollout.fitness;
  b.constraints = rollout.constraints;
  b.violations = rollout.violated_count();
  b.provenance = provenance;
  b.tolerances = tolerances;
  return b;
}

const char* check_name(CheckKind kind) { return kind == CheckKind::kReplay ? "replay" : "optimization"; }

bool BaselineOutcome::passed() const {
  return std::all_of(checks.begin(), checks.end(), [](const CheckResult& c) { return c.passed; });
}

namespace {

/// With tolerances.clear_geometry: the whole-geometry audit of `params`
/// (docs/GEOMETRY.md) recorded in `check`, and its failure when a link
/// touches an obstacle (or the geometry cannot be loaded: the baseline asked
/// for the audit). Runs only on a check that passed so far.
/// `geometry` is the checks' model when it has its geometry (a scenario
/// that constrains the links), else loaded from its scenario on first use.
void audit_check(const Baseline& b, const ScenarioModel& model, std::unique_ptr<ScenarioModel>& geometry,
                 const Eigen::VectorXd& params, const char* whose, CheckResult& check) {
  if (!b.tolerances.clear_geometry || !check.reason.empty()) return;
  try {
    if (!geometry && !model.has_geometry()) geometry = std::make_unique<ScenarioModel>(model.scenario(), true);
    const GeometryAudit audit = audit_geometry(geometry ? *geometry : model, params);
    check.geometry = audit.summary();
    check.touches = audit.touches() ? 1 : 0;
    if (audit.touches()) check.reason = std::string(whose) + " touches an obstacle with its geometry (clear_geometry)";
  } catch (const std::invalid_argument& e) {
    check.reason = std::string("clear_geometry: the audit could not run: ") + e.what();
  }
}

}  // namespace

BaselineOutcome check_baseline(const Baseline& b, const RegressionOptions& options) {
  auto model = std::make_shared<const ScenarioModel>(load_baseline_scenario(b));
  std::unique_ptr<ScenarioModel> geometry;  // loaded once, when clear_geometry asks for an audit the model cannot make
  BaselineOutcome out;
  out.file = b.file;
  out.scenario = b.scenario_path();

  // Replay: the stored priorities under the current controller and physics.
  const Eigen::Map<const Eigen::VectorXd> params(b.params.data(), static_cast<Eigen::Index>(b.params.size()));
  const RolloutResult replay = RolloutProblem(*model).rollout(params, {});
  CheckResult rc;
  rc.kind = CheckKind::kReplay;
  rc.stored_fitness = b.fitness;
  rc.fitness = replay.fitness;
  rc.difference = replay.fitness - b.fitness;
  rc.tolerance = b.tolerances.replay_rel_tol * std::abs(b.fitness);
  rc.stored_violations = b.violations;
  rc.violations = replay.violated_count();
  rc.status = replay.status;
  if (!std::isfinite(replay.fitness))
    rc.reason = "the replay has no finite fitness" + (replay.status.empty() ? "" : " (" + replay.status + ")");
  else if (!(std::abs(rc.difference) <= rc.tolerance))
    rc.reason = "fitness differs by more than replay_rel_tol";
  else if (rc.violations != rc.stored_violations)
    rc.reason = "violation count changed";
  audit_check(b, *model, geometry, params, "the stored solution", rc);
  rc.passed = rc.reason.empty();
  out.checks.push_back(rc);
  out.params = b.params;
  out.fitness = replay.fitness;
  out.constraints = replay.constraints;
  out.violations = replay.violated_count();
  out.evaluations = b.evaluations;

  if (b.kind != BaselineKind::kOptimization || options.replay_only) return out;

  // Optimization: the stored run again, under the current controller and optimizer.
  CheckResult oc;
  oc.kind = CheckKind::kOptimization;
  oc.stored_fitness = b.fitness;
  oc.tolerance = b.tolerances.fitness_drop_tol;
  oc.stored_violations = b.violations;
  ExperimentOptions eo;
  eo.threads = options.threads;
  eo.out_dir = options.run_dir;
  eo.force = true;  // regress --out DIR owns DIR/<baseline>: each check replaces its run
  eo.version = options.version;
  try {
    const ExperimentResult run = run_experiment(*model, eo);
    oc.fitness = run.best.fitness;
    oc.difference = run.best.fitness - b.fitness;
    oc.violations = run.best.violated_count();
    oc.improved = oc.difference > 0.0;
    oc.evaluations = run.evaluations;
    oc.unsafe_evaluations = run.unsafe.unsafe;
    oc.unsafe_fraction = run.unsafe.fraction();
    oc.wall_s = run.wall_s;
    oc.status = run.best.status;
    if (oc.violations != 0)
      oc.reason = "the new best violates " + std::to_string(oc.violations) + " constraints";
    else if (!std::isfinite(run.best.fitness))
      oc.reason = "the new best has no finite fitness";
    else if (!(oc.difference >= -oc.tolerance))
      oc.reason = "best fitness dropped by more than fitness_drop_tol";
    else if (b.tolerances.max_unsafe_fraction && !(oc.unsafe_fraction <= *b.tolerances.max_unsafe_fraction))
      oc.reason = "learning was less safe than max_unsafe_fraction " +
                  format_number(*b.tolerances.max_unsafe_fraction, 6) + ": " + std::to_string(oc.unsafe_evaluations) +
                  " unsafe rollouts, fraction " + format_number(oc.unsafe_fraction, 6);
    audit_check(b, *model, geometry, run.best_params, "the new best", oc);
    out.run_dir = options.run_dir;
    out.params = to_vector(run.best_params);
    out.fitness = run.best.fitness;
    out.constraints = run.best.constraints;
    out.violations = oc.violations;
    out.evaluations = run.evaluations;
  } catch (const ScenarioError& e) {
    // The baseline was validated above, so what is left (an infeasible start
    // for cmaes11-constrained) is the controller change's doing: a failure.
    oc.fitness = std::numeric_limits<double>::quiet_NaN();
    oc.difference = oc.fitness;
    oc.violations = -1;
    oc.reason = std::string("the optimization could not run: ") + e.what();
    out.violations = -1;
  }
  oc.passed = oc.reason.empty();
  out.checks.push_back(oc);
  return out;
}

std::string describe(const BaselineOutcome& outcome, const CheckResult& c) {
  std::ostringstream line;
  line << (c.passed ? "PASS " : "FAIL ") << outcome.file << " " << check_name(c.kind) << ": ";
  if (c.kind == CheckKind::kReplay) {
    line << "fitness " << format_number(c.fitness, 17) << " (stored " << format_number(c.stored_fitness, 17)
         << ", |diff| " << format_number(std::abs(c.difference), 3) << (std::abs(c.difference) <= c.tolerance ? " <= " : " > ")
         << "tol " << format_number(c.tolerance, 3) << "), violations " << c.violations << " (stored "
         << c.stored_violations << ")";
  } else {
    line << "best fitness " << format_number(c.fitness, 12) << " (stored " << format_number(c.stored_fitness, 12)
         << ", diff " << (c.difference > 0.0 ? "+" : "") << format_number(c.difference, 3)
         << (c.improved ? ", improved" : "") << ", allowed drop " << format_number(c.tolerance, 3)
         << "), violations " << c.violations << ", " << c.evaluations << " evaluations, " << c.unsafe_evaluations
         << " unsafe (" << format_number(100.0 * c.unsafe_fraction, 3) << " %), "
         << format_number(c.wall_s, 3) << " s";
  }
  if (!c.status.empty()) line << ", " << c.status;
  if (!c.geometry.empty()) line << ", " << c.geometry;
  if (!c.reason.empty()) line << ": " << c.reason;
  return line.str();
}

ordered_json regression_json(const std::vector<BaselineOutcome>& outcomes, const Provenance& provenance) {
  ordered_json baselines = ordered_json::array();
  int checks = 0, failed = 0;
  for (const auto& o : outcomes) {
    ordered_json list = ordered_json::array();
    for (const auto& c : o.checks) {
      ++checks;
      failed += c.passed ? 0 : 1;
      ordered_json item = {{"check", check_name(c.kind)},
                   {"passed", c.passed},
                   {"stored_fitness", number_or_null(c.stored_fitness)},
                   {"fitness", number_or_null(c.fitness)},
                   {"difference", number_or_null(c.difference)},
                   {"tolerance", number_or_null(c.tolerance)},
                   {"stored_violations", c.stored_violations},
                   {"violations", c.violations},
                   {"status", c.status},
                   {"reason", c.reason}};
      if (c.touches >= 0) {
        item["geometry_touches"] = c.touches == 1;
        item["geometry"] = c.geometry;
      }
      if (c.kind == CheckKind::kOptimization) {
        item["improved"] = c.improved;
        item["evaluations"] = c.evaluations;
        item["unsafe_evaluations"] = c.unsafe_evaluations;
        item["unsafe_fraction"] = number_or_null(c.unsafe_fraction);
        item["wall_s"] = c.wall_s;
      }
      list.push_back(std::move(item));
    }
    baselines.push_back(
        {{"file", o.file}, {"scenario", o.scenario}, {"passed", o.passed()}, {"run_dir", o.run_dir}, {"checks", list}});
  }
  return {{"format", "safeprio-regression"},
          {"provenance", {{"version", provenance.version}, {"commit", provenance.commit}, {"date", provenance.date}}},
          {"baselines", baselines},
          {"summary", {{"baselines", outcomes.size()}, {"checks", checks}, {"passed", checks - failed}, {"failed", failed}}},
          {"passed", failed == 0}};
}

Baseline updated_baseline(const Baseline& baseline, const BaselineOutcome& outcome, const Provenance& provenance) {
  if (outcome.violations != 0 || !std::isfinite(outcome.fitness))
    throw BaselineError(baseline.file + ": not updated: " +
                        (outcome.violations < 0   ? std::string("the optimization could not run")
                         : outcome.violations > 0 ? "the new solution violates " + std::to_string(outcome.violations) +
                                                        " constraints"
                                                  : std::string("the new solution has no finite fitness")) +
                        "; a baseline stores only a safe solution");
  Baseline b = baseline;
  b.params = outcome.params;
  b.fitness = outcome.fitness;
  b.constraints = outcome.constraints;
  b.violations = outcome.violations;
  b.evaluations = outcome.evaluations;
  b.provenance = provenance;
  return b;
}

}  // namespace safeprio::engine
