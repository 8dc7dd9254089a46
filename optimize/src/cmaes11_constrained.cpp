#include "safeprio/optimize/cmaes11_constrained.hpp"

#include "builtin_optimizers.hpp"
#include "cmaes11_family.hpp"
#include "safeprio/optimize/random.hpp"

#include <Eigen/SVD>

#include <array>
#include <cmath>
#include <stdexcept>

namespace safeprio::optimize {

using nlohmann::json;

Cmaes11Params Cmaes11Params::defaults(int n) {
  Cmaes11Params p;
  const double nd = n;
  p.n = n;
  p.d = 1.0 + nd / 2.0;
  p.c = 2.0 / (nd + 2.0);
  p.c_p = 1.0 / 12.0;
  p.p_target = 2.0 / 11.0;
  p.c_plus = 2.0 / (nd * nd + 6.0);
  p.c_minus = 0.4 / (std::pow(nd, 1.6) + 1.0);
  p.c_c = 1.0 / (nd + 2.0);
  p.beta = 0.1 / (nd + 2.0);
  p.stall_iterations = 200 + 50L * n;
  return p;
}

Cmaes11Params Cmaes11Params::from_settings(const OptimizerSettings& settings) {
  Cmaes11Params p = defaults(static_cast<int>(settings.x0.size()));
  const detail::Options o(settings.options, "cmaes11-constrained",
                          {"d", "c", "c_p", "p_target", "c_plus", "c_minus", "c_c", "beta", "sigma0",
                           "tol_x_relative", "tol_fun", "stall_iterations", "max_box_resamples", "f_target"});
  p.d = o.number("d", p.d);
  p.c = o.number("c", p.c);
  p.c_p = o.number("c_p", p.c_p);
  p.p_target = o.number("p_target", p.p_target);
  p.c_plus = o.number("c_plus", p.c_plus);
  p.c_minus = o.number("c_minus", p.c_minus);
  p.c_c = o.number("c_c", p.c_c);
  p.beta = o.number("beta", p.beta);
  p.sigma0 = o.number("sigma0", p.sigma0);
  p.tol_x_relative = o.number("tol_x_relative", p.tol_x_relative);
  p.tol_fun = o.number("tol_fun", p.tol_fun);
  p.stall_iterations = o.integer("stall_iterations", p.stall_iterations);
  p.max_box_resamples = o.integer("max_box_resamples", p.max_box_resamples);
  p.f_target = o.number("f_target", p.f_target);
  auto rate = [](const char* key, double v) {
    if (!(v > 0.0 && v < 1.0))
      throw std::invalid_argument(std::string("cmaes11-constrained options: '") + key + "' must lie in (0, 1)");
  };
  rate("c", p.c);
  rate("c_p", p.c_p);
  rate("p_target", p.p_target);
  rate("c_plus", p.c_plus);
  rate("c_minus", p.c_minus);
  rate("c_c", p.c_c);
  rate("beta", p.beta);
  if (!(p.d > 0.0)) throw std::invalid_argument("cmaes11-constrained options: 'd' must be > 0");
  if (!(p.sigma0 > 0.0 && std::isfinite(p.sigma0)))
    throw std::invalid_argument("cmaes11-constrained options: 'sigma0' must be positive and finite");
  if (p.stall_iterations <= 0 || p.max_box_resamples <= 0)
    throw std::invalid_argument("cmaes11-constrained options: 'stall_iterations' and 'max_box_resamples' must be > 0");
  return p;
}

namespace {

constexpr const char* kName = "cmaes11-constrained";

class Cmaes11Constrained final : public detail::Cmaes11FamilyOptimizer {
 public:
  explicit Cmaes11Constrained(const OptimizerSettings& settings);

  std::string name() const override { return kName; }

  std::vector<Eigen::VectorXd> ask() override;
  void tell(const std::vector<Eigen::VectorXd>& candidates, const std::vector<Evaluation>& evaluations) override;
  std::vector<std::string> stop() const override;
  OptimizerResult result() const override;

  std::vector<std::pair<std::string, double>> diagnostics() const override;
  Eigen::VectorXd mean() const override { return started_ ? x_ : settings_.x0; }
  Eigen::VectorXd standard_deviations() const override { return sigma_ * a_.rowwise().norm(); }

  json state() const override;
  void set_state(const json& state) override;

 private:
  int n() const { return p_.n; }
  int m() const { return settings_.constraint_count; }
  /// Draws z for sample draws_ into z_, az_ = A z, and candidate_ = x + σ A z.
  void draw();
  /// Lists into violated_ the box constraints candidate_ breaks (columns m.. of v_).
  void collect_box_violations();
  /// Arnold & Hansen's constraint update of A (and A⁻¹) for the columns of v_ in violated_.
  void constraint_update();
  /// A ← a·A + b·au·uᵀ where au = A u, and A⁻¹ to match (Sherman–Morrison).
  void scale_rank_one_update(double a, double b, const Eigen::VectorXd& u, const Eigen::VectorXd& au);
  void tell_start(const Evaluation& e);
  void tell_feasible(const Evaluation& e);
  double oldest_ancestor() const { return ancestors_[static_cast<std::size_t>(ancestor_head_)]; }

  const OptimizerSettings settings_;
  const Cmaes11Params p_;
  const double tol_x_;

  // ---- search state (everything below goes into state()) ----
  Eigen::VectorXd x_;       // parent, feasible
  double f_x_ = 0.0;
  double sigma_ = 1.0;
  double p_succ_ = 0.0;
  Eigen::MatrixXd a_, a_inv_;
  Eigen::VectorXd s_;       // search path
  Eigen::MatrixXd v_;       // n × (m + 2n): problem constraints, then lower bounds, then upper bounds
  // f of the last four replaced parents, oldest at ancestor_head_. The oldest is
  // the offspring's fifth-order ancestor (its parent being the first-order one),
  // against which the active update tests; before four replacements, f(x0).
  std::array<double, 4> ancestors_{};
  int ancestor_head_ = 0;
  long draws_ = 0;          // samples drawn: the "generation" of the seeding
  long iterations_ = 0;     // tells
  long box_rejections_ = 0;
  long since_improvement_ = 0;
  double f_reference_ = 0.0;
  bool started_ = false;
  bool degenerate_ = false;
  bool box_exhausted_ = false;
  detail::EvaluationCounts counts_;
  detail::BestTracker best_;
  // pending candidate between ask() and tell()
  bool pending_ = false;
  bool pending_is_parent_ = false;
  Eigen::VectorXd z_, az_;
  std::vector<Eigen::VectorXd> candidate_;  // always one vector, reused

  // ---- workspace (not state) ----
  Eigen::VectorXd w_, p_vec_, q_vec_;
  Eigen::MatrixXd w_cols_;
  std::vector<int> violated_;
};

Cmaes11Constrained::Cmaes11Constrained(const OptimizerSettings& settings)
    : settings_(settings),
      p_((detail::validate_settings(settings, kName), Cmaes11Params::from_settings(settings))),
      tol_x_(p_.tol_x_relative * settings.initial_step.maxCoeff()) {
  const int nn = n();
  x_ = settings_.x0;
  sigma_ = p_.sigma0;
  p_succ_ = p_.p_target;
  a_ = settings_.initial_step.asDiagonal();
  a_inv_ = settings_.initial_step.cwiseInverse().asDiagonal();
  s_ = Eigen::VectorXd::Zero(nn);
  v_ = Eigen::MatrixXd::Zero(nn, m() + 2 * nn);
  z_ = Eigen::VectorXd::Zero(nn);
  az_ = Eigen::VectorXd::Zero(nn);
  candidate_.assign(1, settings_.x0);
  w_.resize(nn);
  p_vec_.resize(nn);
  q_vec_.resize(nn);
  w_cols_.resize(nn, m() + 2 * nn);
  violated_.reserve(static_cast<std::size_t>(m() + 2 * nn));
}

void Cmaes11Constrained::draw() {
  Rng rng(candidate_seed(settings_.seed, static_cast<std::uint64_t>(draws_), 0));
  ++draws_;
  rng.fill_normal(z_);
  az_.noalias() = a_ * z_;
  candidate_[0] = x_ + sigma_ * az_;
}

void Cmaes11Constrained::collect_box_violations() {
  violated_.clear();
  const Eigen::VectorXd& y = candidate_[0];
  for (int i = 0; i < n(); ++i) {
    if (!(y[i] >= settings_.bounds.lower[i])) violated_.push_back(m() + i);
    if (!(y[i] <= settings_.bounds.upper[i])) violated_.push_back(m() + n() + i);
  }
}

std::vector<Eigen::VectorXd> Cmaes11Constrained::ask() {
  if (pending_) return candidate_;
  pending_ = true;
  if (!started_) {
    candidate_[0] = settings_.x0;  // the start is evaluated like any candidate
    return candidate_;
  }
  for (long rejections = 0;; ++rejections) {
    if (degenerate_ || rejections >= p_.max_box_resamples) {
      box_exhausted_ = !degenerate_;
      pending_is_parent_ = true;
      candidate_[0] = x_;
      return candidate_;
    }
    draw();
    collect_box_violations();
    if (violated_.empty()) return candidate_;
    ++box_rejections_;
    constraint_update();
  }
}

void Cmaes11Constrained::constraint_update() {
  const double k = static_cast<double>(violated_.size());
  for (std::size_t i = 0; i < violated_.size(); ++i) {
    auto vj = v_.col(violated_[i]);
    vj = (1.0 - p_.c_c) * vj + p_.c_c * az_;
    w_cols_.col(static_cast<Eigen::Index>(i)).noalias() = a_inv_ * vj;
  }
  // A ← A − Σ_j (β/k) v_j w_jᵀ / ‖w_j‖², applied one rank-one term at a time so
  // that A⁻¹ follows each term by Sherman–Morrison:
  // (B − c v wᵀ)⁻¹ = B⁻¹ + c (B⁻¹v)(wᵀB⁻¹) / (1 − c wᵀB⁻¹v).
  for (std::size_t i = 0; i < violated_.size(); ++i) {
    const auto vj = v_.col(violated_[i]);
    const auto wj = w_cols_.col(static_cast<Eigen::Index>(i));
    const double ww = wj.squaredNorm();
    if (!(ww > 0.0)) continue;
    const double coef = p_.beta / (k * ww);
    if (i == 0) {
      p_vec_ = wj;  // B = A here, so B⁻¹ v_j = w_j
    } else {
      p_vec_.noalias() = a_inv_ * vj;
    }
    q_vec_.noalias() = a_inv_.transpose() * wj;
    const double denom = 1.0 - coef * wj.dot(p_vec_);
    if (!(denom > 1e-12) || !std::isfinite(denom)) {
      degenerate_ = true;
      return;
    }
    a_.noalias() -= coef * vj * wj.transpose();
    a_inv_.noalias() += (coef / denom) * p_vec_ * q_vec_.transpose();
  }
}

void Cmaes11Constrained::scale_rank_one_update(double a, double b, const Eigen::VectorXd& u,
                                               const Eigen::VectorXd& au) {
  // A' = A (aI + b u uᵀ)  ⇒  A'⁻¹ = (1/a) (A⁻¹ − b/(a + b‖u‖²) u (uᵀA⁻¹)).
  const double denom = a + b * u.squaredNorm();
  if (!(denom > 0.0) || !std::isfinite(denom) || !(a > 0.0)) {
    degenerate_ = true;
    return;
  }
  q_vec_.noalias() = a_inv_.transpose() * u;
  a_ *= a;
  a_.noalias() += b * au * u.transpose();
  a_inv_.noalias() -= (b / denom) * u * q_vec_.transpose();
  a_inv_ *= 1.0 / a;
}

void Cmaes11Constrained::tell(const std::vector<Eigen::VectorXd>& candidates,
                              const std::vector<Evaluation>& evaluations) {
  static const std::vector<Eigen::VectorXd> kNothingAsked;
  detail::validate_tell(kName, pending_ ? candidate_ : kNothingAsked, candidates, evaluations, m());
  const Evaluation& e = evaluations[0];
  pending_ = false;
  if (!started_) {
    tell_start(e);  // throws on an infeasible start, before anything is counted
    counts_.add(e, m());
    ++iterations_;
    return;
  }
  counts_.add(e, m());
  ++iterations_;
  if (pending_is_parent_) {  // a re-evaluation of the parent teaches nothing
    pending_is_parent_ = false;
    return;
  }
  best_.offer(candidate_[0], e);
  violated_.clear();
  for (int j = 0; j < m(); ++j)
    if (!(e.g[static_cast<std::size_t>(j)] <= 0.0)) violated_.push_back(j);
  if (!violated_.empty()) {
    constraint_update();  // nothing else changes: no σ, no path, no parent
    return;
  }
  tell_feasible(e);
}

void Cmaes11Constrained::tell_start(const Evaluation& e) {
  if (!e.feasible())
    throw std::invalid_argument(std::string(kName) + ": infeasible start: constraints " +
                                detail::describe_violations(e) +
                                " violated at x0; this method needs a feasible start point");
  if (!e.objective_evaluated || !std::isfinite(e.f))
    throw std::invalid_argument(std::string(kName) + ": the objective at the start x0 is not finite");
  started_ = true;
  x_ = settings_.x0;
  f_x_ = e.f;
  ancestors_.fill(e.f);
  f_reference_ = e.f;
  best_.offer(x_, e);
}

void Cmaes11Constrained::tell_feasible(const Evaluation& e) {
  const double f = e.f;  // NaN compares false: neither a success nor an active update
  const bool success = f <= f_x_;
  // Only feasible samples count towards a stall: in a thin feasible region the
  // constraint updates may need many infeasible samples before progress shows.
  ++since_improvement_;
  if (success) {
    ancestors_[static_cast<std::size_t>(ancestor_head_)] = f_x_;
    ancestor_head_ = (ancestor_head_ + 1) % static_cast<int>(ancestors_.size());
    if (f < f_reference_ - p_.tol_fun * std::max(1.0, std::abs(f_reference_))) {
      f_reference_ = f;
      since_improvement_ = 0;
    }
    x_ = candidate_[0];
    f_x_ = f;
    s_ = (1.0 - p_.c) * s_ + std::sqrt(p_.c * (2.0 - p_.c)) * az_;
    w_.noalias() = a_inv_ * s_;
    const double ww = w_.squaredNorm();
    const double a = std::sqrt(1.0 - p_.c_plus);
    if (ww > 0.0) {
      const double b = a / ww * (std::sqrt(1.0 + p_.c_plus * ww / (1.0 - p_.c_plus)) - 1.0);
      scale_rank_one_update(a, b, w_, s_);
    }
  } else if (f > oldest_ancestor()) {
    const double zz = z_.squaredNorm();
    double c_minus = p_.c_minus;
    if (c_minus * (2.0 * zz - 1.0) > 1.0) c_minus = 1.0 / (2.0 * zz - 1.0);
    const double a = std::sqrt(1.0 + c_minus);
    const double b = a / zz * (std::sqrt(1.0 - c_minus * zz / (1.0 + c_minus)) - 1.0);
    scale_rank_one_update(a, b, z_, az_);
  }
  p_succ_ = (1.0 - p_.c_p) * p_succ_ + p_.c_p * (success ? 1.0 : 0.0);
  sigma_ *= std::exp((p_succ_ - p_.p_target) / (p_.d * (1.0 - p_.p_target)));
  if (!std::isfinite(sigma_) || !(sigma_ > 0.0)) degenerate_ = true;
}

std::vector<std::string> Cmaes11Constrained::stop() const {
  std::vector<std::string> reasons;
  if (counts_.evaluations >= settings_.max_evaluations) reasons.emplace_back("max_evaluations");
  if (!started_) return reasons;
  if (best_.feasible() && best_.f() <= p_.f_target) reasons.emplace_back("f_target");
  if (sigma_ * a_.rowwise().norm().maxCoeff() < tol_x_) reasons.emplace_back("tol_x");
  if (since_improvement_ >= p_.stall_iterations) reasons.emplace_back("stall");
  if (degenerate_ || !a_.allFinite() || !a_inv_.allFinite()) reasons.emplace_back("degenerate_covariance");
  if (box_exhausted_) reasons.emplace_back("box_resampling_exhausted");
  return reasons;
}

OptimizerResult Cmaes11Constrained::result() const {
  return detail::make_result(best_, counts_, iterations_, stop());
}

std::vector<std::pair<std::string, double>> Cmaes11Constrained::diagnostics() const {
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a_);
  const auto& sv = svd.singularValues();
  const double residual =
      (a_ * a_inv_ - Eigen::MatrixXd::Identity(n(), n())).cwiseAbs().maxCoeff();
  return {{"sigma", sigma_},
          {"axis_ratio", sv.maxCoeff() / sv.minCoeff()},
          {"p_succ", p_succ_},
          {"f_parent", started_ ? f_x_ : std::numeric_limits<double>::quiet_NaN()},
          {"box_rejections", static_cast<double>(box_rejections_)},
          {"inverse_residual", residual}};
}

json Cmaes11Constrained::state() const {
  using detail::double_to_json;
  using detail::matrix_to_json;
  using detail::vector_to_json;
  json ancestors = json::array();
  for (double f : ancestors_) ancestors.push_back(double_to_json(f));
  return {{"method", kName},
          {"n", n()},
          {"m", m()},
          {"x", vector_to_json(x_)},
          {"f_x", double_to_json(f_x_)},
          {"sigma", double_to_json(sigma_)},
          {"p_succ", double_to_json(p_succ_)},
          {"A", matrix_to_json(a_)},
          {"A_inv", matrix_to_json(a_inv_)},
          {"s", vector_to_json(s_)},
          {"v", matrix_to_json(v_)},
          {"ancestors", ancestors},
          {"ancestor_head", ancestor_head_},
          {"draws", draws_},
          {"iterations", iterations_},
          {"box_rejections", box_rejections_},
          {"since_improvement", since_improvement_},
          {"f_reference", double_to_json(f_reference_)},
          {"started", started_},
          {"degenerate", degenerate_},
          {"box_exhausted", box_exhausted_},
          {"counts", counts_.to_json()},
          {"best", best_.to_json()},
          {"pending", pending_},
          {"pending_is_parent", pending_is_parent_},
          {"candidate", vector_to_json(candidate_[0])},
          {"z", vector_to_json(z_)},
          {"az", vector_to_json(az_)}};
}

void Cmaes11Constrained::set_state(const json& state) {
  using detail::double_from_json;
  using detail::matrix_from_json;
  using detail::vector_from_json;
  const std::string method(kName);
  auto field = [&](const char* key) -> const json& { return detail::state_field(state, key, method); };
  if (field("method") != kName)
    throw std::invalid_argument(method + " set_state: state of method " + field("method").dump());
  if (field("n").get<int>() != n() || field("m").get<int>() != m())
    throw std::invalid_argument(method + " set_state: state has n=" + field("n").dump() + ", m=" +
                                field("m").dump() + "; this optimizer has n=" + std::to_string(n()) +
                                ", m=" + std::to_string(m()));
  x_ = vector_from_json(field("x"));
  f_x_ = double_from_json(field("f_x"));
  sigma_ = double_from_json(field("sigma"));
  p_succ_ = double_from_json(field("p_succ"));
  a_ = matrix_from_json(field("A"));
  a_inv_ = matrix_from_json(field("A_inv"));
  s_ = vector_from_json(field("s"));
  v_ = matrix_from_json(field("v"));
  const json& ancestors = field("ancestors");
  if (!ancestors.is_array() || ancestors.size() != ancestors_.size())
    throw std::invalid_argument(method + " set_state: 'ancestors' must hold " + std::to_string(ancestors_.size()) +
                                " values");
  for (std::size_t i = 0; i < ancestors_.size(); ++i) ancestors_[i] = double_from_json(ancestors[i]);
  ancestor_head_ = field("ancestor_head").get<int>();
  draws_ = field("draws").get<long>();
  iterations_ = field("iterations").get<long>();
  box_rejections_ = field("box_rejections").get<long>();
  since_improvement_ = field("since_improvement").get<long>();
  f_reference_ = double_from_json(field("f_reference"));
  started_ = field("started").get<bool>();
  degenerate_ = field("degenerate").get<bool>();
  box_exhausted_ = field("box_exhausted").get<bool>();
  counts_ = detail::EvaluationCounts::from_json(field("counts"));
  best_.from_json(field("best"));
  pending_ = field("pending").get<bool>();
  pending_is_parent_ = field("pending_is_parent").get<bool>();
  candidate_[0] = vector_from_json(field("candidate"));
  z_ = vector_from_json(field("z"));
  az_ = vector_from_json(field("az"));
  const auto nn = static_cast<Eigen::Index>(n());
  if (x_.size() != nn || s_.size() != nn || a_.rows() != nn || a_.cols() != nn || a_inv_.rows() != nn ||
      a_inv_.cols() != nn || v_.rows() != nn || v_.cols() != m() + 2 * nn || z_.size() != nn ||
      az_.size() != nn || candidate_[0].size() != nn || ancestor_head_ < 0 ||
      ancestor_head_ >= static_cast<int>(ancestors_.size()))
    throw std::invalid_argument(method + " set_state: vector or matrix sizes do not match the dimension");
}

}  // namespace

std::unique_ptr<Optimizer> detail::make_cmaes11_constrained_optimizer(const OptimizerSettings& settings) {
  return std::make_unique<Cmaes11Constrained>(settings);
}

}  // namespace safeprio::optimize
