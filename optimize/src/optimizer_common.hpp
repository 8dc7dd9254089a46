// Pieces every optimizer shares: settings validation, method options,
// evaluation bookkeeping, best-point tracking and lossless JSON for state.
// Internal to safeprio::optimize (not installed).
#pragma once

#include "safeprio/optimize/json_number.hpp"
#include "safeprio/optimize/optimizer.hpp"

#include <string>
#include <vector>

namespace safeprio::optimize::detail {

// ---- lossless JSON (json_number.hpp) -------------------------------------
using optimize::double_to_json;
/// double_from_json_if, or std::invalid_argument for anything else.
double double_from_json(const nlohmann::json& value);
nlohmann::json vector_to_json(const Eigen::VectorXd& v);
Eigen::VectorXd vector_from_json(const nlohmann::json& value);
/// Row-major list of rows.
nlohmann::json matrix_to_json(const Eigen::MatrixXd& m);
Eigen::MatrixXd matrix_from_json(const nlohmann::json& value);
/// state[key], or std::invalid_argument naming the method and the key.
const nlohmann::json& state_field(const nlohmann::json& state, const char* key, const std::string& method);
/// Throws std::invalid_argument unless state's "method", "n" and "m" are this optimizer's.
void check_state_header(const nlohmann::json& state, const std::string& method, long n, int m);
/// An Evaluation (f, g, objective_evaluated, status), lossless.
nlohmann::json evaluation_to_json(const Evaluation& e);
Evaluation evaluation_from_json(const nlohmann::json& j, const std::string& method);

// ---- settings ------------------------------------------------------------
/// Checks sizes, box, start inside the box, positive finite steps, budget > 0.
void validate_settings(const OptimizerSettings& settings, const std::string& method);

/// Typed access to settings.options that rejects keys the method does not know.
class Options {
 public:
  Options(const nlohmann::json& options, const std::string& method, const std::vector<std::string>& known);
  /// Reads without checking for unknown keys (for a part of a method whose caller checked them).
  static Options unchecked(const nlohmann::json& options, const std::string& method) { return Options(options, method); }
  double number(const char* key, double fallback) const;
  long integer(const char* key, long fallback) const;

 private:
  Options(const nlohmann::json& options, const std::string& method) : options_(options), method_(method) {}
  const nlohmann::json& options_;
  std::string method_;
};

// ---- bookkeeping -----------------------------------------------------------
struct EvaluationCounts {
  long evaluations = 0;
  long objective = 0;
  long constraint = 0;

  void add(const Evaluation& e, int constraint_count);
  nlohmann::json to_json() const;
  static EvaluationCounts from_json(const nlohmann::json& j);
};

/// Best feasible point seen; while none is feasible, the least violating one.
/// "Feasible" means objective evaluated and summed violation Σ max(0, g_j)
/// <= feasibility_tolerance (default 0: every g_j <= 0; NaN never feasible).
class BestTracker {
 public:
  explicit BestTracker(double feasibility_tolerance = 0.0) : tolerance_(feasibility_tolerance) {}
  /// Returns true when (x, e) became the best.
  bool offer(const Eigen::VectorXd& x, const Evaluation& e);
  bool empty() const { return x_.size() == 0; }
  bool feasible() const { return feasible_; }
  double f() const { return f_; }
  double violation() const { return violation_; }
  const Eigen::VectorXd& x() const { return x_; }
  /// Fills x_best, f_best, feasible, violation.
  void fill(OptimizerResult& result) const;

  nlohmann::json to_json() const;
  void from_json(const nlohmann::json& j);

 private:
  Eigen::VectorXd x_;
  double f_ = std::numeric_limits<double>::quiet_NaN();
  double violation_ = std::numeric_limits<double>::infinity();
  bool feasible_ = false;
  double tolerance_ = 0.0;
};

/// The result every method reports.
OptimizerResult make_result(const BestTracker& best, const EvaluationCounts& counts, long iterations,
                            std::vector<std::string> stop_reasons);

/// Checks a tell() against what ask() handed out; throws std::invalid_argument.
void validate_tell(const std::string& method, const std::vector<Eigen::VectorXd>& asked,
                   const std::vector<Eigen::VectorXd>& candidates, const std::vector<Evaluation>& evaluations,
                   int constraint_count);

/// "j=3 (g=0.25), j=5 (g=1e-3)" for the violated constraints of e.
std::string describe_violations(const Evaluation& e);

}  // namespace safeprio::optimize::detail
