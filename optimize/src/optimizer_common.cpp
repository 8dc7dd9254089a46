#include "optimizer_common.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace safeprio::optimize::detail {

using nlohmann::json;

double double_from_json(const json& value) {
  if (const auto x = double_from_json_if(value)) return *x;
  throw std::invalid_argument("optimizer state: expected a number or \"nan\"/\"inf\"/\"-inf\", got " +
                              value.dump());
}

json vector_to_json(const Eigen::VectorXd& v) {
  json out = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(double_to_json(v[i]));
  return out;
}

Eigen::VectorXd vector_from_json(const json& value) {
  if (!value.is_array()) throw std::invalid_argument("optimizer state: expected an array, got " + value.dump());
  Eigen::VectorXd v(static_cast<Eigen::Index>(value.size()));
  for (std::size_t i = 0; i < value.size(); ++i) v[static_cast<Eigen::Index>(i)] = double_from_json(value[i]);
  return v;
}

json matrix_to_json(const Eigen::MatrixXd& m) {
  json out = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) out.push_back(vector_to_json(m.row(r).transpose()));
  return out;
}

Eigen::MatrixXd matrix_from_json(const json& value) {
  if (!value.is_array()) throw std::invalid_argument("optimizer state: expected a matrix (array of rows)");
  const auto rows = static_cast<Eigen::Index>(value.size());
  const Eigen::Index cols = rows > 0 ? static_cast<Eigen::Index>(value[0].size()) : 0;
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r) {
    const Eigen::VectorXd row = vector_from_json(value[static_cast<std::size_t>(r)]);
    if (row.size() != cols) throw std::invalid_argument("optimizer state: matrix rows differ in length");
    m.row(r) = row.transpose();
  }
  return m;
}

const json& state_field(const json& state, const char* key, const std::string& method) {
  if (!state.is_object() || !state.contains(key))
    throw std::invalid_argument(method + " state: missing key '" + key + "'");
  return state.at(key);
}

void check_state_header(const json& state, const std::string& method, long n, int m) {
  if (state_field(state, "method", method) != method)
    throw std::invalid_argument(method + " set_state: state of method " + state.at("method").dump());
  if (state_field(state, "n", method).get<long>() != n || state_field(state, "m", method).get<int>() != m)
    throw std::invalid_argument(method + " set_state: state has n=" + state.at("n").dump() + ", m=" +
                                state.at("m").dump() + "; this optimizer has n=" + std::to_string(n) +
                                ", m=" + std::to_string(m));
}

json evaluation_to_json(const Evaluation& e) {
  json g = json::array();
  for (double v : e.g) g.push_back(double_to_json(v));
  return {{"f", double_to_json(e.f)}, {"g", g}, {"objective_evaluated", e.objective_evaluated}, {"status", e.status}};
}

Evaluation evaluation_from_json(const json& j, const std::string& method) {
  Evaluation e;
  e.f = double_from_json(state_field(j, "f", method));
  for (const auto& g : state_field(j, "g", method)) e.g.push_back(double_from_json(g));
  e.objective_evaluated = state_field(j, "objective_evaluated", method).get<bool>();
  e.status = state_field(j, "status", method).get<std::string>();
  return e;
}

void validate_settings(const OptimizerSettings& s, const std::string& method) {
  const auto n = s.bounds.lower.size();
  auto fail = [&](const std::string& what) { throw std::invalid_argument(method + " settings: " + what); };
  if (n == 0) fail("bounds are empty (dimension 0)");
  if (s.bounds.upper.size() != n) fail("bounds.lower and bounds.upper differ in size");
  if (s.x0.size() != n)
    fail("x0 has " + std::to_string(s.x0.size()) + " entries, expected the dimension " + std::to_string(n));
  if (s.initial_step.size() != n)
    fail("initial_step has " + std::to_string(s.initial_step.size()) + " entries, expected " + std::to_string(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    std::string at = std::to_string(i);  // (built in place: GCC 12 warns falsely on "[" + to_string)
    at.insert(at.begin(), '[');
    at.push_back(']');
    if (!(std::isfinite(s.bounds.lower[i]) && std::isfinite(s.bounds.upper[i]) &&
          s.bounds.lower[i] < s.bounds.upper[i]))
      fail("bounds" + at + " must be finite with lower < upper");
    if (!(s.x0[i] >= s.bounds.lower[i] && s.x0[i] <= s.bounds.upper[i]))
      fail("x0" + at + " = " + std::to_string(s.x0[i]) + " lies outside the box");
    if (!(std::isfinite(s.initial_step[i]) && s.initial_step[i] > 0.0))
      fail("initial_step" + at + " must be positive and finite");
  }
  if (s.constraint_count < 0) fail("constraint_count must be >= 0");
  if (s.max_evaluations <= 0) fail("max_evaluations (budget) must be > 0, got " + std::to_string(s.max_evaluations));
  if (!s.options.is_object()) fail("options must be a JSON object");
}

Options::Options(const json& options, const std::string& method, const std::vector<std::string>& known)
    : options_(options), method_(method) {
  for (const auto& [key, value] : options_.items()) {
    bool found = false;
    for (const auto& k : known) found = found || key == k;
    if (!found) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw std::invalid_argument(method_ + " options: unknown key '" + key + "' (known: " + list + ")");
    }
    if (!value.is_number())
      throw std::invalid_argument(method_ + " options: '" + key + "' must be a number, got " + value.dump());
  }
}

double Options::number(const char* key, double fallback) const {
  return options_.contains(key) ? options_.at(key).get<double>() : fallback;
}

long Options::integer(const char* key, long fallback) const {
  if (!options_.contains(key)) return fallback;
  const auto& v = options_.at(key);
  if (v.is_number_integer()) return v.get<long>();
  // Scenario files hand every number over as a double: 12 and 12.0 are the same option.
  if (v.is_number_float()) {
    const double x = v.get<double>();
    if (std::isfinite(x) && x == std::floor(x) && std::abs(x) <= 9e15) return static_cast<long>(x);
  }
  throw std::invalid_argument(method_ + " options: '" + key + "' must be an integer, got " + v.dump());
}

void EvaluationCounts::add(const Evaluation& e, int constraint_count) {
  ++evaluations;
  if (e.objective_evaluated) ++objective;
  if (constraint_count > 0) ++constraint;
}

json EvaluationCounts::to_json() const {
  return {{"evaluations", evaluations}, {"objective", objective}, {"constraint", constraint}};
}

EvaluationCounts EvaluationCounts::from_json(const json& j) {
  return {j.at("evaluations").get<long>(), j.at("objective").get<long>(), j.at("constraint").get<long>()};
}

bool BestTracker::offer(const Eigen::VectorXd& x, const Evaluation& e) {
  const double violation = e.violation();  // NaN constraints count as +inf
  const bool feasible = violation <= tolerance_ && e.objective_evaluated && !std::isnan(e.f);
  bool better;
  if (empty()) {
    better = true;
  } else if (feasible != feasible_) {
    better = feasible;
  } else if (feasible) {
    better = e.f < f_;
  } else {
    better = violation < violation_ || (violation == violation_ && e.objective_evaluated && e.f < f_);
  }
  if (!better) return false;
  x_ = x;
  f_ = e.objective_evaluated ? e.f : std::numeric_limits<double>::quiet_NaN();
  violation_ = violation;
  feasible_ = feasible;
  return true;
}

void BestTracker::fill(OptimizerResult& r) const {
  r.x_best = x_;
  r.f_best = f_;
  r.feasible = feasible_;
  r.violation = empty() ? std::numeric_limits<double>::quiet_NaN() : violation_;
}

json BestTracker::to_json() const {
  return {{"x", vector_to_json(x_)},
          {"f", double_to_json(f_)},
          {"violation", double_to_json(violation_)},
          {"feasible", feasible_}};
}

void BestTracker::from_json(const json& j) {
  x_ = vector_from_json(j.at("x"));
  f_ = double_from_json(j.at("f"));
  violation_ = double_from_json(j.at("violation"));
  feasible_ = j.at("feasible").get<bool>();
}

OptimizerResult make_result(const BestTracker& best, const EvaluationCounts& counts, long iterations,
                            std::vector<std::string> stop_reasons) {
  OptimizerResult r;
  best.fill(r);
  r.evaluations = counts.evaluations;
  r.objective_evaluations = counts.objective;
  r.constraint_evaluations = counts.constraint;
  r.iterations = iterations;
  r.stop_reasons = std::move(stop_reasons);
  return r;
}

void validate_tell(const std::string& method, const std::vector<Eigen::VectorXd>& asked,
                   const std::vector<Eigen::VectorXd>& candidates, const std::vector<Evaluation>& evaluations,
                   int constraint_count) {
  auto fail = [&](const std::string& what) { throw std::invalid_argument(method + " tell(): " + what); };
  if (asked.empty()) fail("called without a pending ask()");
  if (candidates.size() != asked.size() || evaluations.size() != asked.size())
    fail("expected " + std::to_string(asked.size()) + " candidates and evaluations, got " +
         std::to_string(candidates.size()) + " and " + std::to_string(evaluations.size()));
  for (std::size_t k = 0; k < asked.size(); ++k) {
    if (candidates[k].size() != asked[k].size() || candidates[k] != asked[k])
      fail("candidate " + std::to_string(k) + " is not the one ask() returned");
    if (static_cast<int>(evaluations[k].g.size()) != constraint_count)
      fail("evaluation " + std::to_string(k) + " has " + std::to_string(evaluations[k].g.size()) +
           " constraint values, expected " + std::to_string(constraint_count));
  }
}

std::string describe_violations(const Evaluation& e) {
  std::ostringstream out;
  out.precision(6);
  bool first = true;
  for (std::size_t j = 0; j < e.g.size(); ++j) {
    if (std::isnan(e.g[j]) || e.g[j] > 0.0) {
      out << (first ? "" : ", ") << "j=" << j << " (g=" << e.g[j] << ")";
      first = false;
    }
  }
  if (!e.status.empty()) out << (first ? "" : "; ") << "status: " << e.status;
  return out.str();
}

}  // namespace safeprio::optimize::detail
