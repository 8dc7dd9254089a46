// A constrained black-box problem: minimize f(x) subject to g(x) <= 0 and a box.
//
// Sign convention: everything in optimize/ MINIMIZES. The robot side maximizes a
// fitness φ and hands the optimizers f = −φ (engine/ flips the sign, in exactly
// one place, and flips it back when reporting).
#pragma once

#include <Eigen/Core>

#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace safeprio::optimize {

/// Box bounds lower <= x <= upper (each of the problem's dimension).
struct Bounds {
  Eigen::VectorXd lower;
  Eigen::VectorXd upper;
  Eigen::VectorXd width() const { return upper - lower; }
  bool contains(const Eigen::VectorXd& x) const;
};

/// What a method needs from one evaluation.
enum class EvaluationMode {
  /// Objective and all constraints.
  kFull,
  /// Constraints first; the objective only when every constraint holds. A
  /// problem may also stop computing constraints once one is violated (a
  /// rollout that stops at its first violation); the values it leaves are then
  /// lower bounds, with the violated ones > 0.
  kConstraintsFirst,
  /// As kConstraintsFirst, and every g_j a signed margin: the worst value the
  /// constraint reached (a rollout reports the max over its samples whatever
  /// the scenario's aggregation), so that a safe point tells how far it is
  /// from each limit. For the safe-exploration methods (safe_exploration.hpp).
  kMargins,
};

/// kConstraintsFirst or kMargins: the objective only when every constraint holds.
inline bool constraints_first(EvaluationMode mode) { return mode != EvaluationMode::kFull; }

/// Result of evaluating one point.
struct Evaluation {
  double f = std::numeric_limits<double>::quiet_NaN();  ///< objective; NaN when not evaluated
  std::vector<double> g;            ///< inequality constraints, g_j <= 0 is feasible
  bool objective_evaluated = true;  ///< false when kConstraintsFirst skipped the objective
  std::string status;               ///< empty, or why the point failed (e.g. "diverged")
  /// Executions behind this evaluation: 1 for a point or a single rollout, the
  /// rollouts that ran for a robust one (K, fewer after an early stop).
  int rollouts = 1;
  /// Of those, how many were unsafe; -1: not recorded, derived from unsafe().
  int unsafe_rollouts = -1;

  /// Summed violation Σ_j max(0, g_j).
  double violation() const;
  /// Number of constraints with g_j > tol.
  int violated_count(double tol = 0.0) const;
  /// Every g_j <= tol (and no NaN).
  bool feasible(double tol = 0.0) const;
  /// The execution was unsafe (docs/SAFE_LEARNING.md): a constraint value of
  /// what actually ran is > 0 or NaN, or it failed or stopped early (a status;
  /// a rollout stops early only at a violation). The one definition every
  /// count of unsafe evaluations uses.
  bool unsafe() const { return !feasible() || !status.empty(); }
  /// unsafe_rollouts, or unsafe() as 0/1 when it was not recorded.
  int unsafe_rollout_count() const { return unsafe_rollouts >= 0 ? unsafe_rollouts : (unsafe() ? 1 : 0); }
};

/// unsafe / total, NaN when nothing was evaluated.
inline double unsafe_fraction(long unsafe, long total) {
  return total > 0 ? static_cast<double>(unsafe) / static_cast<double>(total)
                   : std::numeric_limits<double>::quiet_NaN();
}

class Problem {
 public:
  virtual ~Problem() = default;

  virtual std::string name() const = 0;
  virtual int dimension() const = 0;
  virtual int constraint_count() const = 0;
  virtual Bounds bounds() const = 0;

  /// Evaluates x (dim dimension()). Must be thread-safe for const use: batch
  /// evaluators call it concurrently on one instance.
  virtual Evaluation evaluate(const Eigen::VectorXd& x, EvaluationMode mode) const = 0;

  /// Known optimum x* and f* when the problem has one (analytic benchmarks).
  virtual std::optional<Eigen::VectorXd> optimum() const { return std::nullopt; }
  virtual std::optional<double> optimal_value() const { return std::nullopt; }
  /// A feasible start published with the problem, when there is one.
  virtual std::optional<Eigen::VectorXd> published_start() const { return std::nullopt; }
};

}  // namespace safeprio::optimize
