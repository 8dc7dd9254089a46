// Shared test fixtures for the optimizers: smooth unconstrained functions with
// known optima, a problem decorator that audits every evaluated point, and a
// driver that records when a run first reaches a target.
#pragma once

#include "safeprio/optimize/analytic_problems.hpp"
#include "safeprio/optimize/feasible_start.hpp"
#include "safeprio/optimize/optimizer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace safeprio::optimize::testing {

/// Unconstrained f on the box [-5, 5]^n with its minimum f = 0.
class SmoothFunction final : public Problem {
 public:
  enum class Kind { kSphere, kEllipsoid, kRosenbrock };
  SmoothFunction(Kind kind, int n) : kind_(kind), n_(n) {}

  std::string name() const override {
    switch (kind_) {
      case Kind::kSphere: return "sphere";
      case Kind::kEllipsoid: return "ellipsoid";
      case Kind::kRosenbrock: return "rosenbrock";
    }
    return "?";
  }
  int dimension() const override { return n_; }
  int constraint_count() const override { return 0; }
  Bounds bounds() const override {
    return {Eigen::VectorXd::Constant(n_, -5.0), Eigen::VectorXd::Constant(n_, 5.0)};
  }
  Evaluation evaluate(const Eigen::VectorXd& x, EvaluationMode) const override {
    Evaluation e;
    double f = 0.0;
    switch (kind_) {
      case Kind::kSphere: f = x.squaredNorm(); break;
      case Kind::kEllipsoid:  // condition number 1e6
        for (int i = 0; i < n_; ++i) f += std::pow(1e6, static_cast<double>(i) / (n_ - 1)) * x[i] * x[i];
        break;
      case Kind::kRosenbrock:
        for (int i = 0; i + 1 < n_; ++i) f += 100.0 * std::pow(x[i] * x[i] - x[i + 1], 2) + std::pow(x[i] - 1.0, 2);
        break;
    }
    e.f = f;
    return e;
  }
  std::optional<double> optimal_value() const override { return 0.0; }

 private:
  Kind kind_;
  int n_;
};

/// Forwards to a problem and records whether any evaluated point left the box.
class AuditedProblem final : public Problem {
 public:
  explicit AuditedProblem(const Problem& inner) : inner_(inner), box_(inner.bounds()) {}
  std::string name() const override { return inner_.name(); }
  int dimension() const override { return inner_.dimension(); }
  int constraint_count() const override { return inner_.constraint_count(); }
  Bounds bounds() const override { return box_; }
  Evaluation evaluate(const Eigen::VectorXd& x, EvaluationMode mode) const override {
    if (!box_.contains(x)) outside_box_ = true;
    return inner_.evaluate(x, mode);
  }
  std::optional<Eigen::VectorXd> optimum() const override { return inner_.optimum(); }
  std::optional<double> optimal_value() const override { return inner_.optimal_value(); }
  std::optional<Eigen::VectorXd> published_start() const override { return inner_.published_start(); }
  bool any_outside_box() const { return outside_box_; }

 private:
  const Problem& inner_;
  Bounds box_;
  mutable bool outside_box_ = false;
};

/// The paper's protocol: start at the (published or found) feasible start,
/// initial step 0.1 × box width.
inline OptimizerSettings settings_for(const Problem& problem, std::uint64_t seed, long budget,
                                      nlohmann::json options = nlohmann::json::object()) {
  OptimizerSettings s;
  s.bounds = problem.bounds();
  s.x0 = feasible_start(problem);
  s.initial_step = 0.1 * s.bounds.width();
  s.constraint_count = problem.constraint_count();
  s.seed = seed;
  s.max_evaluations = budget;
  s.options = std::move(options);
  return s;
}

/// Success as docs/PAPER.md §4.8 defines it: f − f* <= tol·max(1, |f*|) at a feasible point.
inline bool reached(const OptimizerResult& r, double f_star, double tol) {
  return r.feasible && r.f_best - f_star <= tol * std::max(1.0, std::abs(f_star));
}

struct TargetRun {
  OptimizerResult result;
  long objective_evaluations_to_target = -1;  ///< -1: never reached
  long evaluations_to_target = -1;
  bool parent_always_feasible = true;  ///< mean() feasible after every tell (for (1+1))
  bool any_outside_box = false;
};

/// Runs `algo` on `problem` until it stops, recording when the best feasible f
/// first came within `tol` of f*.
inline TargetRun run_to_target(const std::string& algo, const Problem& problem, const OptimizerSettings& settings,
                               double tol, bool check_parent_feasible) {
  AuditedProblem audited(problem);
  const double f_star = problem.optimal_value().value();
  auto optimizer = make_optimizer(algo, settings);
  TargetRun out;
  out.result = run(*optimizer, audited, [&](const Optimizer& o) {
    if (check_parent_feasible) {
      const Evaluation parent = problem.evaluate(o.mean(), EvaluationMode::kFull);
      if (!parent.feasible() || !problem.bounds().contains(o.mean())) out.parent_always_feasible = false;
    }
    if (out.objective_evaluations_to_target < 0) {
      const OptimizerResult r = o.result();
      if (reached(r, f_star, tol)) {
        out.objective_evaluations_to_target = r.objective_evaluations;
        out.evaluations_to_target = r.evaluations;
      }
    }
  });
  out.any_outside_box = audited.any_outside_box();
  return out;
}

inline double median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const std::size_t h = v.size() / 2;
  return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
}

/// Seeded repetitions of one method on one analytic problem.
struct Study {
  int runs = 0;
  int successes = 0;            ///< reached the target within the objective budget
  int parent_infeasible_runs = 0;
  int outside_box_runs = 0;
  double median_objective_evaluations = 0;  ///< over successful runs, to the target
  std::vector<double> objective_evaluations;
};

inline Study study(const std::string& algo, const std::string& problem_name, int seeds, long budget, double tol,
                   long objective_budget, bool check_parent_feasible,
                   const nlohmann::json& options = nlohmann::json::object()) {
  const auto problem = make_analytic_problem(problem_name);
  Study st;
  for (int seed = 1; seed <= seeds; ++seed) {
    const TargetRun r = run_to_target(algo, *problem, settings_for(*problem, static_cast<std::uint64_t>(seed), budget, options),
                                      tol, check_parent_feasible);
    ++st.runs;
    if (r.objective_evaluations_to_target >= 0 && r.objective_evaluations_to_target <= objective_budget) {
      ++st.successes;
      st.objective_evaluations.push_back(static_cast<double>(r.objective_evaluations_to_target));
    }
    if (!r.parent_always_feasible) ++st.parent_infeasible_runs;
    if (r.any_outside_box) ++st.outside_box_runs;
  }
  st.median_objective_evaluations = median(st.objective_evaluations);
  return st;
}

/// A result's numbers, bit for bit, as text (for exact comparisons).
inline std::string result_bits(const OptimizerResult& r) {
  std::string out;
  auto add = [&](double v) {
    std::uint64_t u;
    std::memcpy(&u, &v, sizeof u);
    out += std::to_string(u) + ' ';
  };
  for (Eigen::Index i = 0; i < r.x_best.size(); ++i) add(r.x_best[i]);
  add(r.f_best);
  out += std::to_string(r.evaluations) + ' ' + std::to_string(r.objective_evaluations) + ' ' +
         std::to_string(r.iterations) + (r.feasible ? " feasible" : " infeasible");
  return out;
}

/// The acceptance criterion of the (1+1) and of its variants on the analytic
/// suite: g06, g07, g09, g10 and HB from the feasible start, 8 seeds × 40000
/// evaluations, each reached (1e-6 relative, 20000 objective evaluations) in
/// at least 7 of 8 runs with the parent feasible after every iteration and no
/// point outside the box. Prints each problem's figures; returns what fell short ("" = none).
inline std::string analytic_suite_shortfalls(const std::string& algo) {
  std::string shortfalls;
  for (const std::string name : {"g06", "g07", "g09", "g10", "HB"}) {
    const Study st = study(algo, name, 8, 40000, 1e-6, 20000, true);
    std::printf("  %-5s reached %d of %d, median objective evaluations %.0f\n", name.c_str(), st.successes, st.runs,
                st.median_objective_evaluations);
    if (st.successes < 7) shortfalls += name + ": reached in " + std::to_string(st.successes) + " of 8 runs; ";
    if (st.parent_infeasible_runs + st.outside_box_runs > 0) shortfalls += name + ": left the feasible box; ";
  }
  return shortfalls;
}

/// A run to the end, one candidate per ask (the (1+1) family): every asked
/// point, and whether the best was feasible after every tell (judged on the
/// problem itself, not on the optimizer's own flag). `after_tell`, when given,
/// sees the optimizer after each tell.
struct Trace {
  OptimizerResult result;
  std::vector<Eigen::VectorXd> asked;
  bool best_always_feasible = true;
};

inline Trace traced_run(const std::string& algo, const Problem& problem, const OptimizerSettings& s,
                        const std::function<void(const Optimizer&)>& after_tell = {}) {
  auto opt = make_optimizer(algo, s);
  Trace t;
  while (opt->stop().empty()) {
    const auto x = opt->ask();
    t.asked.push_back(x[0]);
    opt->tell(x, {problem.evaluate(x[0], opt->evaluation_mode())});
    const OptimizerResult r = opt->result();
    if (!r.feasible || !problem.evaluate(r.x_best, EvaluationMode::kFull).feasible()) t.best_always_feasible = false;
    if (after_tell) after_tell(*opt);
  }
  t.result = opt->result();
  return t;
}

/// The interface of the (1+1) family: `algo` is registered under its name,
/// needs a feasible start, evaluates constraints first and first asks for the
/// start (g09). Returns what differs ("" = nothing).
inline std::string family_interface_mismatches(const std::string& algo) {
  std::string mismatches;
  const auto names = optimizer_names();
  if (std::find(names.begin(), names.end(), algo) == names.end()) mismatches += "not registered; ";
  const auto g09 = make_analytic_problem("g09");
  const OptimizerSettings s = settings_for(*g09, 1, 100);
  auto opt = make_optimizer(algo, s);
  if (opt->name() != algo) mismatches += "named " + opt->name() + "; ";
  if (!opt->needs_feasible_start()) mismatches += "needs no feasible start; ";
  if (opt->evaluation_mode() != EvaluationMode::kConstraintsFirst) mismatches += "not constraints first; ";
  if (opt->ask()[0] != s.x0) mismatches += "the first candidate is not the start; ";
  return mismatches;
}

/// Whether a run of `algo` on g07 from the infeasible x0 = (10, ..., 10) went
/// through instead of throwing std::invalid_argument.
inline bool infeasible_start_accepted(const std::string& algo) {
  const auto g07 = make_analytic_problem("g07");
  OptimizerSettings s = settings_for(*g07, 1, 1000);
  s.x0 = Eigen::VectorXd::Constant(10, 10.0);  // violates g07's constraints
  auto opt = make_optimizer(algo, s);
  try {
    run(*opt, *g07);
  } catch (const std::invalid_argument&) {
    return false;
  }
  return true;
}

/// Each of `bad` (the options of a settings_for(problem, 1, 1000)) must be
/// rejected at construction with a std::invalid_argument naming `algo`.
/// Returns what was not ("" = all were).
inline std::string bad_options_accepted(const std::string& algo, const Problem& problem,
                                        const std::vector<nlohmann::json>& bad) {
  std::string accepted;
  for (const nlohmann::json& options : bad) {
    try {
      make_optimizer(algo, settings_for(problem, 1, 1000, options));
      accepted += "accepted " + options.dump() + "; ";
    } catch (const std::invalid_argument& e) {
      if (std::strstr(e.what(), algo.c_str()) == nullptr) accepted += std::string("unnamed: ") + e.what() + "; ";
    }
  }
  return accepted;
}

/// For each number of tells in `tells`, once between tell() and ask() and once
/// between ask() and tell(): checkpoints a run of `algo` there (as JSON text),
/// resumes it in a fresh optimizer and runs it to the end. The resumed state
/// must dump as the checkpoint, and the resumed run must end bitwise as the
/// uninterrupted one. `at_checkpoint` (when given) sees the run before it is
/// checkpointed. Returns what differed ("" = nothing).
inline std::string checkpoint_mismatches(const std::string& algo, const Problem& problem, const OptimizerSettings& s,
                                         const std::vector<int>& tells,
                                         const std::function<void(const Optimizer&, int tells)>& at_checkpoint = {}) {
  auto whole = make_optimizer(algo, s);
  const OptimizerResult r_whole = run(*whole, problem);
  std::string mismatches;
  for (const int count : tells) {
    for (const bool mid_ask : {false, true}) {
      const std::string where = std::to_string(count) + (mid_ask ? " tells and an ask: " : " tells: ");
      auto first = make_optimizer(algo, s);
      for (int i = 0; i < count; ++i) {
        const auto x = first->ask();
        first->tell(x, {problem.evaluate(x[0], EvaluationMode::kConstraintsFirst)});
      }
      if (at_checkpoint) at_checkpoint(*first, count);
      if (mid_ask) first->ask();
      const std::string checkpoint = first->state().dump();
      auto resumed = make_optimizer(algo, s);
      resumed->set_state(nlohmann::json::parse(checkpoint));
      if (resumed->state().dump() != checkpoint) mismatches += where + "the resumed state differs; ";
      if (result_bits(run(*resumed, problem)) != result_bits(r_whole)) mismatches += where + "the result differs; ";
      if (resumed->state().dump() != whole->state().dump()) mismatches += where + "the final state differs; ";
    }
  }
  return mismatches;
}

/// set_state must reject the state of `algo` on another problem and the state
/// of `other_algo` on the same one. Returns what it accepted ("" = neither).
inline std::string foreign_state_accepted(const std::string& algo, const std::string& other_algo) {
  const auto g07 = make_analytic_problem("g07");
  const auto g09 = make_analytic_problem("g09");
  auto a = make_optimizer(algo, settings_for(*g07, 1, 100));
  auto b = make_optimizer(algo, settings_for(*g09, 1, 100));
  auto c = make_optimizer(other_algo, settings_for(*g07, 1, 100));
  std::string accepted;
  auto rejects = [](Optimizer& into, const nlohmann::json& state) {
    try {
      into.set_state(state);
    } catch (const std::invalid_argument&) {
      return true;
    }
    return false;
  };
  if (!rejects(*b, a->state())) accepted += "the state of another problem; ";
  if (!rejects(*a, c->state())) accepted += "the state of " + other_algo + "; ";
  return accepted;
}

}  // namespace safeprio::optimize::testing
