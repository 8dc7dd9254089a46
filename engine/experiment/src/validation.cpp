#include "safeprio/engine/experiment/validation.hpp"

#include "safeprio/engine/batch/batch_evaluator.hpp"
#include "safeprio/optimize/fork_join.hpp"
#include "safeprio/engine/rollout/rollout.hpp"
#include "safeprio/optimize/json_number.hpp"

#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>

namespace safeprio::engine {

using optimize::number_or_null;

double sample_quantile(std::vector<double> values, double p) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  const double h = p * static_cast<double>(values.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (h - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

std::vector<double> ValidationSummary::fitness() const {
  std::vector<double> out;
  for (const auto& s : per_sample) out.push_back(s.fitness);
  return out;
}

nlohmann::json ValidationSummary::json() const {
  const std::vector<double> phi = fitness();
  double mean = 0.0;
  for (double f : phi) mean += f;
  mean = phi.empty() ? std::numeric_limits<double>::quiet_NaN() : mean / static_cast<double>(phi.size());
  nlohmann::json quantiles = nlohmann::json::object();
  for (const auto& [name, p] : std::vector<std::pair<const char*, double>>{
           {"min", 0.0}, {"q05", 0.05}, {"q25", 0.25}, {"median", 0.5}, {"q75", 0.75}, {"q95", 0.95}, {"max", 1.0}})
    quantiles[name] = number_or_null(sample_quantile(phi, p));
  quantiles["mean"] = number_or_null(mean);
  nlohmann::json constraints = nlohmann::json::array();
  int worst_index = -1;
  for (std::size_t i = 0; i < constraint_names.size(); ++i) {
    constraints.push_back({{"name", constraint_names[i]},
                           {"worst", number_or_null(worst[i])},
                           {"violated_samples", violated_samples[i]}});
    if (worst_index < 0 || worst[i] > worst[static_cast<std::size_t>(worst_index)] || std::isnan(worst[i]))
      worst_index = static_cast<int>(i);
  }
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& s : per_sample)
    rows.push_back({{"fitness", number_or_null(s.fitness)}, {"safe", s.safe}, {"violations", s.violations},
                    {"status", s.status}});
  return {{"samples", samples},
          {"seed", seed},
          {"domain", "validation"},
          {"safe", safe},
          {"safe_fraction", safe_fraction()},
          {"nominal", {{"fitness", number_or_null(nominal_fitness)}, {"safe", nominal_safe}}},
          {"fitness", quantiles},
          {"constraints", constraints},
          {"worst_constraint", worst_index >= 0 ? constraint_names[static_cast<std::size_t>(worst_index)] : ""},
          {"per_sample", rows}};
}

ValidationSummary validate_solution(const ScenarioModel& model, const Eigen::VectorXd& params,
                                    const ValidationOptions& options) {
  const Scenario& s = model.scenario();
  if (!s.robustness.present)
    throw ScenarioError(s.error_prefix("robustness") +
                        "validate needs a robustness section (the perturbation distributions to sample)");
  if (options.samples < 1) throw std::invalid_argument("validate: samples must be >= 1");
  if (params.size() != s.parameter_count())
    throw std::invalid_argument("validate: expected " + std::to_string(s.parameter_count()) + " parameters, got " +
                                std::to_string(params.size()));
  ValidationSummary out;
  out.samples = options.samples;
  out.seed = options.seed;
  out.constraint_names = model.constraint_names();
  std::vector<RolloutResult> results(static_cast<std::size_t>(options.samples));
  RolloutResult nominal;
  const auto run = [&](int i) {
    if (i == options.samples) {
      nominal = Rollout(model).run(params);
      return;
    }
    const Perturbation p = sample_perturbation(
        s, model.dof(), perturbation_seed(options.seed, PerturbationDomain::kValidation, static_cast<std::uint64_t>(i)));
    RolloutResult r = Rollout(model, p).run(params);
    r.series = {};
    results[static_cast<std::size_t>(i)] = std::move(r);
  };
  tbb::task_arena arena(resolve_thread_count(options.threads));
  optimize::ForkJoin edges;
  arena.execute(edges.task([&] { tbb::parallel_for(0, options.samples + 1, edges.task(run)); }));
  edges.join();

  out.nominal_fitness = nominal.fitness;
  out.nominal_safe = nominal.feasible() && !nominal.diverged;
  const std::size_t n_constraints = out.constraint_names.size();
  out.worst.assign(n_constraints, -std::numeric_limits<double>::infinity());
  out.violated_samples.assign(n_constraints, 0);
  for (const RolloutResult& r : results) {
    ValidationSample sample;
    sample.fitness = r.fitness;
    sample.violations = r.violated_count();
    sample.safe = sample.violations == 0 && !r.diverged;
    sample.status = r.status;
    out.safe += sample.safe ? 1 : 0;
    for (std::size_t i = 0; i < n_constraints; ++i) {
      const double g = r.constraints[i];
      if (!(g <= 0.0)) ++out.violated_samples[i];
      if (std::isnan(out.worst[i])) continue;
      if (std::isnan(g) || g > out.worst[i]) out.worst[i] = g;
    }
    out.per_sample.push_back(std::move(sample));
  }
  return out;
}

Eigen::VectorXd read_best_params(const std::string& path, int dimension) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path + ": cannot open the result file");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(path + ": not valid JSON: " + e.what());
  }
  if (!j.is_object() || !j.contains("best_params"))
    throw std::invalid_argument(path + ": best_params: missing key (expected the result.json of safeprio optimize)");
  const nlohmann::json& list = j["best_params"];
  if (!list.is_array()) throw std::invalid_argument(path + ": best_params: expected a list of numbers");
  Eigen::VectorXd params(static_cast<Eigen::Index>(list.size()));
  for (std::size_t i = 0; i < list.size(); ++i) {
    if (!list[i].is_number())
      throw std::invalid_argument(path + ": best_params[" + std::to_string(i) + "]: expected a finite number");
    params(static_cast<Eigen::Index>(i)) = list[i].get<double>();
  }
  if (params.size() != dimension)
    throw std::invalid_argument(path + ": best_params: expected " + std::to_string(dimension) +
                                " values for this scenario, got " + std::to_string(params.size()));
  return params;
}

}  // namespace safeprio::engine
