// "cmaes11-restarts": the constrained (1+1)-CMA-ES ("cmaes11-constrained",
// Arnold & Hansen, GECCO 2012) restarted from the best feasible point found
// so far. The restart scheme is the one of IPOP/BIPOP-CMA-ES (Auger & Hansen,
// CEC 2005; Hansen, GECCO 2009) transposed to a single-parent strategy: a
// local run ends when it stagnates, and the next one starts afresh (new
// Cholesky factor A = diag(initial_step), new constraint vectors, new seed)
// with a step size that alternates between the regimes of BIPOP: large
// (sigma0, to explore) and small (sigma0 · small_sigma_factor^k, to refine
// around the incumbent). Unlike IPOP/BIPOP, which restart from a random
// point, every local run starts at the best FEASIBLE point found so far, so
// each local run has the feasible start the (1+1) needs and the method never
// returns an infeasible point (the best is feasible from the first told
// evaluation, x0, onwards).
//
// The restart start point costs no evaluation: its evaluation is already
// known, so it is told to the new local run directly.
//
// A local run stagnates when (i) the inner (1+1) reports a stop reason other
// than "max_evaluations" (tol_x, stall, degenerate covariance, box resampling
// exhausted), or (ii) the best feasible f of the local run has not improved by
// more than tol_fun (relative) in `patience` consecutive FEASIBLE samples of
// that run. Counting feasible samples only keeps a run alive while the (1+1)
// is still learning a thin feasible region from its infeasible samples (the
// analytic problems g07 and g10 need long infeasible streaks; counting every
// evaluation restarted them before they converged, docs/FIFTH_METHOD.md). The
// default patience is the length of a run of failures that has probability
// below 10⁻³ at the (1+1)'s target success probability 2/11: 35 samples.
//
// The first local run is the plain (1+1) with the same seed: until the first
// restart, both methods ask for bitwise the same points.
#include "builtin_optimizers.hpp"
#include "cmaes11_family.hpp"
#include "safeprio/optimize/cmaes11_restarts.hpp"
#include "safeprio/optimize/random.hpp"

#include <cmath>
#include <stdexcept>

namespace safeprio::optimize {

using nlohmann::json;

namespace {

constexpr const char* kName = "cmaes11-restarts";
constexpr const char* kInner = "cmaes11-constrained";

}  // namespace

long Cmaes11RestartParams::patience_for(double p_target) {
  // Feasible samples that all fail, in a row, with probability below 1/1000
  // when the success probability is at the (1+1)'s target.
  return static_cast<long>(std::ceil(std::log(1e-3) / std::log(1.0 - p_target)));
}

Cmaes11RestartParams Cmaes11RestartParams::defaults(int n) {
  Cmaes11RestartParams p;
  p.patience = patience_for(Cmaes11Params::defaults(n).p_target);
  return p;
}

Cmaes11RestartParams Cmaes11RestartParams::from_settings(const OptimizerSettings& settings) {
  Cmaes11RestartParams p = defaults(static_cast<int>(settings.x0.size()));
  json own;
  const std::vector<std::string> keys = {"sigma0", "small_sigma_factor", "patience", "tol_fun", "f_target"};
  detail::split_wrapper_options(settings.options, keys, own, p.inner_options);
  const detail::Options o(own, kName, keys);
  p.sigma0 = o.number("sigma0", p.sigma0);
  p.small_sigma_factor = o.number("small_sigma_factor", p.small_sigma_factor);
  const Cmaes11Params inner = detail::inner_cmaes11_params(settings, p.inner_options, kName);
  // A number (YAML scenarios hand every option over as a double) with an integer value.
  const double patience = o.number("patience", static_cast<double>(patience_for(inner.p_target)));
  if (!(patience >= 1.0 && patience <= 1e9 && patience == std::floor(patience)))
    throw std::invalid_argument(std::string(kName) + " options: 'patience' must be an integer in [1, 1e9]");
  p.patience = static_cast<long>(patience);
  p.tol_fun = o.number("tol_fun", p.tol_fun);
  p.f_target = o.number("f_target", p.f_target);
  if (!(p.sigma0 > 0.0 && std::isfinite(p.sigma0)))
    throw std::invalid_argument(std::string(kName) + " options: 'sigma0' must be positive and finite");
  if (!(p.small_sigma_factor > 0.0 && p.small_sigma_factor < 1.0))
    throw std::invalid_argument(std::string(kName) + " options: 'small_sigma_factor' must lie in (0, 1)");
  if (!(p.tol_fun >= 0.0)) throw std::invalid_argument(std::string(kName) + " options: 'tol_fun' must be >= 0");
  return p;
}

long Cmaes11RestartParams::local_patience(long restart) const {
  // IPOP doubles the population at each restart, so that the effort of a
  // local run grows until it suffices; a single parent doubles its patience.
  const long capped = std::min(restart, 30L);
  return patience << capped;
}

double Cmaes11RestartParams::restart_sigma(long restart) const {
  if (restart == 0) return sigma0;
  // BIPOP's alternation of regimes: odd restarts small and shrinking (refine
  // around the incumbent), even restarts large (explore from it).
  if (restart % 2 == 0) return sigma0;
  return sigma0 * std::pow(small_sigma_factor, static_cast<double>((restart + 1) / 2));
}

namespace {

class Cmaes11Restarts final : public detail::Cmaes11FamilyOptimizer {
 public:
  explicit Cmaes11Restarts(const OptimizerSettings& settings)
      : settings_(settings),
        p_((detail::validate_settings(settings, kName), Cmaes11RestartParams::from_settings(settings))) {
    start_local(settings_.x0, nullptr);
  }

  std::string name() const override { return kName; }

  std::vector<Eigen::VectorXd> ask() override { return inner_->ask(); }
  void tell(const std::vector<Eigen::VectorXd>& candidates, const std::vector<Evaluation>& evaluations) override;
  std::vector<std::string> stop() const override;
  OptimizerResult result() const override { return record_.result(stop()); }

  std::vector<std::pair<std::string, double>> diagnostics() const override {
    auto d = inner_->diagnostics();
    d.emplace_back("restarts", static_cast<double>(restart_));
    d.emplace_back("local_sigma0", p_.restart_sigma(restart_));
    return d;
  }
  Eigen::VectorXd mean() const override { return inner_->mean(); }
  Eigen::VectorXd standard_deviations() const override { return inner_->standard_deviations(); }

  json state() const override;
  void set_state(const json& state) override;

 private:
  int m() const { return settings_.constraint_count; }
  /// Settings of local run restart_ started at x0 with the budget left.
  OptimizerSettings local_settings(const Eigen::VectorXd& x0) const;
  /// New inner (1+1) at x0; when `known` is given it is x0's evaluation, told
  /// to the inner run without spending an evaluation.
  void start_local(const Eigen::VectorXd& x0, const Evaluation* known);
  bool local_stagnated() const;

  const OptimizerSettings settings_;
  const Cmaes11RestartParams p_;

  // ---- search state (all in state()) ----
  std::unique_ptr<Optimizer> inner_;
  Eigen::VectorXd local_x0_;
  long restart_ = 0;            // index of the running local run
  long local_start_ = 0;        // record_.counts.evaluations when it started
  long local_feasible_ = 0;     // feasible evaluations of the local run
  long local_best_at_ = 0;      // local_feasible_ at its last improvement
  double local_best_f_ = std::numeric_limits<double>::infinity();
  detail::WrapperRecord record_;  // its best_evaluation is told to a restarted run
};

OptimizerSettings Cmaes11Restarts::local_settings(const Eigen::VectorXd& x0) const {
  OptimizerSettings s = settings_;
  s.x0 = x0;
  s.seed = restart_ == 0 ? settings_.seed : repetition_seed(settings_.seed, static_cast<std::uint64_t>(restart_));
  // The inner run's own budget: what is left, plus the start evaluation it is
  // told for free after a restart.
  s.max_evaluations = settings_.max_evaluations - local_start_ + (restart_ == 0 ? 0 : 1);
  s.options = p_.inner_options;
  s.options["sigma0"] = p_.restart_sigma(restart_);
  return s;
}

void Cmaes11Restarts::start_local(const Eigen::VectorXd& x0, const Evaluation* known) {
  local_x0_ = x0;
  local_start_ = record_.counts.evaluations;
  local_feasible_ = 0;
  local_best_at_ = 0;
  inner_ = make_optimizer(kInner, local_settings(x0));
  local_best_f_ = std::numeric_limits<double>::infinity();
  if (known) {
    const auto first = inner_->ask();  // x0
    inner_->tell(first, {*known});
    local_best_f_ = known->f;
  }
}

void Cmaes11Restarts::tell(const std::vector<Eigen::VectorXd>& candidates,
                           const std::vector<Evaluation>& evaluations) {
  inner_->tell(candidates, evaluations);  // validates; throws on an infeasible start
  const Evaluation& e = evaluations[0];
  record_.add(candidates[0], e, m());
  if (e.feasible() && e.objective_evaluated) {
    ++local_feasible_;
    // (The first feasible sample of a run always improves on its +inf.)
    if (!std::isfinite(local_best_f_) ||
        e.f < local_best_f_ - p_.tol_fun * std::max(1.0, std::abs(local_best_f_))) {
      local_best_f_ = e.f;
      local_best_at_ = local_feasible_;
    }
  }
  if (record_.counts.evaluations < settings_.max_evaluations && local_stagnated() && record_.best.feasible()) {
    ++restart_;
    start_local(record_.best.x(), &record_.best_evaluation);
  }
}

bool Cmaes11Restarts::local_stagnated() const {
  if (local_feasible_ - local_best_at_ >= p_.local_patience(restart_)) return true;
  for (const auto& reason : inner_->stop())
    if (reason != "max_evaluations") return true;
  return false;
}

std::vector<std::string> Cmaes11Restarts::stop() const {
  return record_.stop(settings_.max_evaluations, p_.f_target);
}

json Cmaes11Restarts::state() const {
  using detail::double_to_json;
  using detail::vector_to_json;
  json out = {{"inner", inner_->state()},
              {"local_x0", vector_to_json(local_x0_)},
              {"restart", restart_},
              {"local_start", local_start_},
              {"local_feasible", local_feasible_},
              {"local_best_at", local_best_at_},
              {"local_best_f", double_to_json(local_best_f_)}};
  record_.write_state(out, kName, settings_.x0.size(), m());
  return out;
}

void Cmaes11Restarts::set_state(const json& state) {
  const std::string method(kName);
  auto field = [&](const char* key) -> const json& { return detail::state_field(state, key, method); };
  detail::check_state_header(state, method, settings_.x0.size(), m());
  const Eigen::VectorXd local_x0 = detail::vector_from_json(field("local_x0"));
  if (local_x0.size() != settings_.x0.size())
    throw std::invalid_argument(method + " set_state: 'local_x0' does not match the dimension");
  restart_ = field("restart").get<long>();
  local_start_ = field("local_start").get<long>();
  if (restart_ < 0 || local_start_ < 0 || local_start_ > settings_.max_evaluations)
    throw std::invalid_argument(method + " set_state: 'restart' or 'local_start' out of range");
  local_x0_ = local_x0;
  inner_ = make_optimizer(kInner, local_settings(local_x0_));
  inner_->set_state(field("inner"));
  local_feasible_ = field("local_feasible").get<long>();
  local_best_at_ = field("local_best_at").get<long>();
  local_best_f_ = detail::double_from_json(field("local_best_f"));
  record_.read_state(state, method);
}

}  // namespace

std::unique_ptr<Optimizer> detail::make_cmaes11_restarts_optimizer(const OptimizerSettings& settings) {
  return std::make_unique<Cmaes11Restarts>(settings);
}

}  // namespace safeprio::optimize
