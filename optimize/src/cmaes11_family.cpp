#include "cmaes11_family.hpp"

#include <algorithm>
#include <stdexcept>

namespace safeprio::optimize::detail {

using nlohmann::json;

void split_wrapper_options(const json& options, const std::vector<std::string>& own_keys, json& own, json& inner) {
  own = json::object();
  inner = json::object();
  for (const auto& [key, value] : options.items()) {
    if (std::find(own_keys.begin(), own_keys.end(), key) != own_keys.end())
      own[key] = value;
    else
      inner[key] = value;
  }
}

Cmaes11Params inner_cmaes11_params(const OptimizerSettings& settings, const json& inner_options,
                                   const std::string& method) {
  OptimizerSettings probe = settings;
  probe.options = inner_options;
  try {
    return Cmaes11Params::from_settings(probe);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(method + ": " + e.what());
  }
}

void WrapperRecord::add(const Eigen::VectorXd& x, const Evaluation& e, int constraint_count) {
  counts.add(e, constraint_count);
  ++iterations;
  if (best.offer(x, e)) best_evaluation = e;
}

std::vector<std::string> WrapperRecord::stop(long max_evaluations, double f_target) const {
  std::vector<std::string> reasons;
  if (counts.evaluations >= max_evaluations) reasons.emplace_back("max_evaluations");
  if (best.feasible() && best.f() <= f_target) reasons.emplace_back("f_target");
  return reasons;
}

void WrapperRecord::write_state(json& state, const std::string& method, long n, int m) const {
  state["method"] = method;
  state["n"] = n;
  state["m"] = m;
  state["iterations"] = iterations;
  state["counts"] = counts.to_json();
  state["best"] = best.to_json();
  state["best_evaluation"] = evaluation_to_json(best_evaluation);
}

void WrapperRecord::read_state(const json& state, const std::string& method) {
  iterations = state_field(state, "iterations", method).get<long>();
  counts = EvaluationCounts::from_json(state_field(state, "counts", method));
  best.from_json(state_field(state, "best", method));
  best_evaluation = evaluation_from_json(state_field(state, "best_evaluation", method), method);
}

}  // namespace safeprio::optimize::detail
