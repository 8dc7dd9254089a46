// "slsqp": NLopt's SLSQP (Kraft's sequential least-squares QP with BFGS) as the
// deterministic baseline standing in for the paper's Matlab fmincon/SQP.
//
// NLopt drives its own loop through callbacks, so it runs on a dedicated
// thread that hands every point it needs out through ask() and blocks until
// tell() answers. Exactly one side runs at a time (a strict hand-off under one
// mutex), so the method is as deterministic as a serial one.
//
// Gradients are finite differences, and every difference point is a real,
// counted evaluation: a gradient request at x becomes one ask() batch of x and
// its n perturbed points (forward: x + h_i e_i; central: x ± h_i e_i), with
// h_i = √ε·max(1, |x_i|) (√ε ≈ 1.49e-8 forward, ε^(1/3) ≈ 6.1e-6 central; the
// usual fmincon-like steps). A perturbation that would leave the box is taken
// on the other side, so every asked point is inside the box.
//
// Box bounds go to NLopt, which keeps its iterates inside them.
//
// SLSQP walks active constraints from slightly outside and its returned point
// may be an earlier iterate (docs/PAPER.md §3.5), so the result is the best point
// among everything evaluated (including difference points) that is feasible
// within `feasibility_tolerance` (default 0: g_j <= 0 exactly). To make its
// final iterates land inside rather than just outside, NLopt sees each
// constraint shifted by a small margin: g_j + margin·(1 + |g_j(x0)|) <= 0
// (option `constraint_margin`, default 1e-9). The margin does not always
// suffice: on g06 the iterates after the start stay about 3e-9 outside, so by
// this strict rule the result is the start. `bench analytic` therefore judges
// every method by one feasibility tolerance over all the points it evaluated
// (optimize/benchmark_suite.hpp, docs/BENCHMARKS.md), not by this result.
//
// Small budgets: a gradient costs 1 + n evaluations (1 + 2n central). A batch
// that no longer fits the budget is not evaluated; when it starts at a new
// iterate, that iterate alone is evaluated instead, and the run stops on
// "max_evaluations". So every budget >= 1 evaluates at least the start, which
// is then the result (as with the (1+1) methods); a budget below 1 + n
// evaluates the start only.
//
// Options: gradient ("forward" = 0 / "central" = 1, numeric), xtol_rel
// (1e-10), ftol_rel (1e-12), constraint_margin, feasibility_tolerance.
//
// State: NLopt keeps SLSQP's internals to itself, so state() records every
// answered evaluation, and set_state() restarts NLopt from x0 and replays them
// (SLSQP is deterministic: it asks for the same points again), verified point
// by point. That restores the exact search at the cost of storing the history.
#include "builtin_optimizers.hpp"
#include "optimizer_common.hpp"

#include <nlopt.hpp>

#include <cmath>
#include <condition_variable>
#include <exception>
#include <limits>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>

namespace safeprio::optimize {
namespace {

using nlohmann::json;

constexpr const char* kName = "slsqp";

struct SlsqpParams {
  bool central = false;
  double xtol_rel = 1e-10;
  double ftol_rel = 1e-12;
  double constraint_margin = 1e-9;
  double feasibility_tolerance = 0.0;
};

struct AnsweredEvaluation {
  Eigen::VectorXd x;
  Evaluation e;
};

class SlsqpOptimizer final : public Optimizer {
 public:
  explicit SlsqpOptimizer(const OptimizerSettings& settings) : settings_(settings) {
    detail::validate_settings(settings_, kName);
    const detail::Options options(settings_.options, kName,
                                  {"gradient", "xtol_rel", "ftol_rel", "constraint_margin", "feasibility_tolerance"});
    const long gradient = options.integer("gradient", 0);
    if (gradient != 0 && gradient != 1)
      throw std::invalid_argument("slsqp options: 'gradient' must be 0 (forward) or 1 (central)");
    params_.central = gradient == 1;
    params_.xtol_rel = options.number("xtol_rel", params_.xtol_rel);
    params_.ftol_rel = options.number("ftol_rel", params_.ftol_rel);
    params_.constraint_margin = options.number("constraint_margin", params_.constraint_margin);
    params_.feasibility_tolerance = options.number("feasibility_tolerance", params_.feasibility_tolerance);
    if (!(params_.constraint_margin >= 0.0) || !(params_.feasibility_tolerance >= 0.0))
      throw std::invalid_argument("slsqp options: constraint_margin and feasibility_tolerance must be >= 0");
    start_worker();
  }

  ~SlsqpOptimizer() override { stop_worker(); }

  std::string name() const override { return kName; }

  std::vector<Eigen::VectorXd> ask() override {
    std::lock_guard lock(mutex_);
    if (!request_) throw std::logic_error("slsqp: ask() after NLopt finished (check stop() first)");
    return *request_;
  }

  void tell(const std::vector<Eigen::VectorXd>& candidates, const std::vector<Evaluation>& evaluations) override {
    std::unique_lock lock(mutex_);
    if (!request_) throw std::logic_error("slsqp: tell() without a pending ask()");
    detail::validate_tell(kName, *request_, candidates, evaluations, settings_.constraint_count);
    for (std::size_t k = 0; k < candidates.size(); ++k) record(candidates[k], evaluations[k]);
    ++iterations_;
    answer_ = evaluations;
    request_.reset();
    cv_.notify_all();
    // Wait for NLopt's next request (or its end) so that stop() is exact now.
    cv_.wait(lock, [&] { return request_.has_value() || finished_; });
  }

  std::vector<std::string> stop() const override {
    std::lock_guard lock(mutex_);
    return stop_reasons_locked();
  }

  OptimizerResult result() const override {
    std::lock_guard lock(mutex_);
    OptimizerResult r;
    if (best_) {
      r.x_best = best_->x;
      r.f_best = best_->e.f;
      r.violation = best_->e.violation();
      r.feasible = best_feasible_;
    }
    r.evaluations = counts_.evaluations;
    r.objective_evaluations = counts_.objective;
    r.constraint_evaluations = counts_.constraint;
    r.iterations = iterations_;
    r.stop_reasons = stop_reasons_locked();
    return r;
  }

  std::vector<std::pair<std::string, double>> diagnostics() const override {
    std::lock_guard lock(mutex_);
    return {{"batches", static_cast<double>(iterations_)}};  // one per NLopt point request
  }

  json state() const override {
    std::lock_guard lock(mutex_);
    json history = json::array();
    for (const auto& a : history_) {
      json g = json::array();
      for (double gj : a.e.g) g.push_back(detail::double_to_json(gj));
      history.push_back({{"x", detail::vector_to_json(a.x)}, {"f", detail::double_to_json(a.e.f)}, {"g", g}});
    }
    return {{"method", kName}, {"history", history}};
  }

  void set_state(const json& state) override {
    const json& history = detail::state_field(state, "history", kName);
    std::vector<AnsweredEvaluation> replay;
    for (const auto& item : history) {
      AnsweredEvaluation a;
      a.x = detail::vector_from_json(detail::state_field(item, "x", kName));
      a.e.f = detail::double_from_json(detail::state_field(item, "f", kName));
      for (const auto& gj : detail::state_field(item, "g", kName)) a.e.g.push_back(detail::double_from_json(gj));
      replay.push_back(std::move(a));
    }
    stop_worker();
    reset_bookkeeping();
    start_worker();
    std::size_t next = 0;
    while (next < replay.size()) {
      if (!stop().empty()) throw std::invalid_argument("slsqp state: NLopt finished before the history was replayed");
      const std::vector<Eigen::VectorXd> asked = ask();
      std::vector<Evaluation> answers;
      for (const auto& x : asked) {
        if (next >= replay.size() || replay[next].x != x)
          throw std::invalid_argument("slsqp state: history does not match this problem's settings");
        answers.push_back(replay[next++].e);
      }
      tell(asked, answers);
    }
  }

 private:
  // ---- bookkeeping (caller holds mutex_) ----------------------------------
  void record(const Eigen::VectorXd& x, const Evaluation& e) {
    counts_.add(e, settings_.constraint_count);
    history_.push_back({x, e});
    const bool feasible = e.objective_evaluated && !std::isnan(e.f) && e.feasible(params_.feasibility_tolerance);
    bool better;
    if (!best_) {
      better = true;
    } else if (feasible != best_feasible_) {
      better = feasible;
    } else if (feasible) {
      better = e.f < best_->e.f;
    } else {
      better = e.violation() < best_->e.violation();
    }
    if (better) {
      best_ = AnsweredEvaluation{x, e};
      best_feasible_ = feasible;
    }
  }

  std::vector<std::string> stop_reasons_locked() const {
    std::vector<std::string> reasons;
    if (counts_.evaluations >= settings_.max_evaluations || budget_exhausted_) reasons.emplace_back("max_evaluations");
    if (finished_ && !budget_exhausted_) reasons.push_back(nlopt_reason_);
    return reasons;
  }

  void reset_bookkeeping() {
    counts_ = {};
    history_.clear();
    best_.reset();
    best_feasible_ = false;
    iterations_ = 0;
    budget_exhausted_ = false;
    nlopt_reason_.clear();
    margins_.clear();
    cache_ = {};
  }

  // ---- worker thread -------------------------------------------------------
  void start_worker() {
    finished_ = false;
    abort_ = false;
    worker_ = std::thread([this] { work(); });
    std::unique_lock lock(mutex_);
    cv_.wait(lock, [&] { return request_.has_value() || finished_; });
  }

  void stop_worker() {
    {
      std::lock_guard lock(mutex_);
      abort_ = true;
      cv_.notify_all();
    }
    if (worker_.joinable()) worker_.join();
    request_.reset();
  }

  /// Called on the worker: hands `points` to ask() and waits for tell().
  /// Throws nlopt::forced_stop when the batch would exceed the budget or the
  /// optimizer is being destroyed. When `first_is_iterate` (points[0] is a new
  /// iterate, the rest its difference points) and the whole batch does not fit
  /// but one more evaluation does, the iterate alone is evaluated first (so a
  /// budget below 1 + n still evaluates the start, and the last budget unit is
  /// spent on the newest iterate rather than left unused), then the run stops.
  std::vector<Evaluation> evaluate_batch(std::vector<Eigen::VectorXd> points, bool first_is_iterate) {
    std::unique_lock lock(mutex_);
    const long remaining = settings_.max_evaluations - counts_.evaluations;
    if (static_cast<long>(points.size()) > remaining) {
      if (first_is_iterate && remaining >= 1) {
        points.resize(1);
        request_ = std::move(points);
        cv_.notify_all();
        cv_.wait(lock, [&] { return !request_.has_value() || abort_; });
      }
      budget_exhausted_ = true;
      throw nlopt::forced_stop();
    }
    request_ = std::move(points);
    cv_.notify_all();
    cv_.wait(lock, [&] { return !request_.has_value() || abort_; });
    if (abort_) throw nlopt::forced_stop();
    return std::move(answer_);
  }

  /// f, g at x, and their finite-difference gradients when asked for.
  struct PointData {
    Eigen::VectorXd x;
    double f = 0.0;
    std::vector<double> g;
    bool has_gradient = false;
    Eigen::VectorXd grad_f;
    Eigen::MatrixXd jac_g;  // m × n
  };

  const PointData& point(const Eigen::VectorXd& x, bool need_gradient) {
    if (cache_.x.size() == x.size() && cache_.x == x && (cache_.has_gradient || !need_gradient)) return cache_;
    const Eigen::Index n = x.size();
    const bool have_base = cache_.x.size() == n && cache_.x == x;
    std::vector<Eigen::VectorXd> points;
    if (!have_base) points.push_back(x);
    Eigen::VectorXd step = Eigen::VectorXd::Zero(n);
    std::vector<char> two_sided(static_cast<std::size_t>(n), 0);
    if (need_gradient) {
      const double base_step = params_.central ? std::cbrt(std::numeric_limits<double>::epsilon())
                                               : std::sqrt(std::numeric_limits<double>::epsilon());
      for (Eigen::Index i = 0; i < n; ++i) {
        const double h = base_step * std::max(1.0, std::abs(x[i]));
        const bool fits_up = x[i] + h <= settings_.bounds.upper[i];
        const bool fits_down = x[i] - h >= settings_.bounds.lower[i];
        if (params_.central && fits_up && fits_down) {
          step[i] = h;
          two_sided[static_cast<std::size_t>(i)] = 1;
          Eigen::VectorXd up = x, down = x;
          up[i] += h;
          down[i] -= h;
          points.push_back(up);
          points.push_back(down);
        } else {
          step[i] = fits_up ? h : -h;  // one-sided, into the box
          Eigen::VectorXd moved = x;
          moved[i] += step[i];
          points.push_back(moved);
        }
      }
    }
    const std::vector<Evaluation> values = evaluate_batch(points, !have_base);
    std::size_t k = 0;
    if (!have_base) {
      cache_ = PointData{};
      cache_.x = x;
      cache_.f = values[k].f;
      cache_.g = values[k].g;
      ++k;
    }
    if (need_gradient) {
      const auto m = static_cast<Eigen::Index>(cache_.g.size());
      cache_.grad_f.resize(n);
      cache_.jac_g.resize(m, n);
      for (Eigen::Index i = 0; i < n; ++i) {
        if (two_sided[static_cast<std::size_t>(i)]) {
          const Evaluation& up = values[k];
          const Evaluation& down = values[k + 1];
          cache_.grad_f[i] = (up.f - down.f) / (2.0 * step[i]);
          for (Eigen::Index j = 0; j < m; ++j)
            cache_.jac_g(j, i) = (up.g[static_cast<std::size_t>(j)] - down.g[static_cast<std::size_t>(j)]) /
                                 (2.0 * step[i]);
          k += 2;
        } else {
          const Evaluation& moved = values[k];
          cache_.grad_f[i] = (moved.f - cache_.f) / step[i];
          for (Eigen::Index j = 0; j < m; ++j)
            cache_.jac_g(j, i) =
                (moved.g[static_cast<std::size_t>(j)] - cache_.g[static_cast<std::size_t>(j)]) / step[i];
          k += 1;
        }
      }
      cache_.has_gradient = true;
    }
    if (margins_.empty()) {
      // Margins are fixed by the start point, the first point NLopt evaluates.
      for (double gj : cache_.g) margins_.push_back(params_.constraint_margin * (1.0 + std::abs(gj)));
    }
    return cache_;
  }

  static double objective(unsigned n, const double* x, double* grad, void* data) {
    auto& self = *static_cast<SlsqpOptimizer*>(data);
    const PointData& p = self.point(Eigen::Map<const Eigen::VectorXd>(x, n), grad != nullptr);
    if (grad) Eigen::Map<Eigen::VectorXd>(grad, n) = p.grad_f;
    return std::isnan(p.f) ? HUGE_VAL : p.f;
  }

  static void constraints(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data) {
    auto& self = *static_cast<SlsqpOptimizer*>(data);
    const PointData& p = self.point(Eigen::Map<const Eigen::VectorXd>(x, n), grad != nullptr);
    for (unsigned j = 0; j < m; ++j) result[j] = std::isnan(p.g[j]) ? HUGE_VAL : p.g[j] + self.margins_[j];
    // NLopt wants grad[j·n + i] = ∂c_j/∂x_i: the row-major Jacobian.
    if (grad) Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(grad, m, n) = p.jac_g;
  }

  void work() {
    std::string reason;
    try {
      const auto n = static_cast<unsigned>(settings_.x0.size());
      nlopt::opt opt(nlopt::LD_SLSQP, n);
      opt.set_lower_bounds(std::vector<double>(settings_.bounds.lower.data(), settings_.bounds.lower.data() + n));
      opt.set_upper_bounds(std::vector<double>(settings_.bounds.upper.data(), settings_.bounds.upper.data() + n));
      opt.set_min_objective(objective, this);
      if (settings_.constraint_count > 0) {
        opt.add_inequality_mconstraint(constraints, this,
                                       std::vector<double>(static_cast<std::size_t>(settings_.constraint_count), 0.0));
      }
      opt.set_xtol_rel(params_.xtol_rel);
      opt.set_ftol_rel(params_.ftol_rel);
      std::vector<double> x(settings_.x0.data(), settings_.x0.data() + n);
      double f = 0.0;
      const nlopt::result code = opt.optimize(x, f);
      reason = code == nlopt::XTOL_REACHED   ? "xtol_rel"
               : code == nlopt::FTOL_REACHED ? "ftol_rel"
               : code == nlopt::SUCCESS      ? "converged"
                                             : "nlopt_result_" + std::to_string(static_cast<int>(code));
    } catch (const nlopt::forced_stop&) {
      reason = "forced_stop";
    } catch (const nlopt::roundoff_limited&) {
      reason = "roundoff_limited";
    } catch (const std::exception& e) {
      reason = std::string("nlopt_failure: ") + e.what();
    }
    std::lock_guard lock(mutex_);
    nlopt_reason_ = reason;
    finished_ = true;
    request_.reset();
    cv_.notify_all();
  }

  OptimizerSettings settings_;
  SlsqpParams params_;

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::thread worker_;
  std::optional<std::vector<Eigen::VectorXd>> request_;  // points NLopt waits for
  std::vector<Evaluation> answer_;
  bool finished_ = false;
  bool abort_ = false;
  bool budget_exhausted_ = false;
  std::string nlopt_reason_;

  // Worker-side (touched only while the worker runs and the caller waits).
  PointData cache_;
  std::vector<double> margins_;

  detail::EvaluationCounts counts_;
  std::vector<AnsweredEvaluation> history_;
  std::optional<AnsweredEvaluation> best_;
  bool best_feasible_ = false;
  long iterations_ = 0;
};

}  // namespace

namespace detail {
// Registered in optimizer.cpp's kBuiltinOptimizers as {"slsqp", &make_slsqp_optimizer}.
std::unique_ptr<Optimizer> make_slsqp_optimizer(const OptimizerSettings& settings) {
  return std::make_unique<SlsqpOptimizer>(settings);
}
}  // namespace detail

}  // namespace safeprio::optimize
