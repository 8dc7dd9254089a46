#include "safeprio/optimize/cmaes.hpp"

#include "builtin_optimizers.hpp"
#include "cmaes_options.hpp"
#include "optimizer_common.hpp"
#include "safeprio/optimize/box_transform.hpp"
#include "safeprio/optimize/random.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace safeprio::optimize {

using nlohmann::json;

CmaesParams CmaesParams::defaults(int n, int lambda) {
  if (n <= 0) throw std::invalid_argument("cmaes: dimension must be > 0");
  CmaesParams p;
  const double nd = n;
  p.n = n;
  p.lambda = lambda > 0 ? lambda : 4 + static_cast<int>(std::floor(3.0 * std::log(nd)));
  if (p.lambda < 2) throw std::invalid_argument("cmaes options: 'lambda' must be >= 2");
  p.mu = p.lambda / 2;
  p.weights.resize(p.mu);
  for (int i = 0; i < p.mu; ++i) p.weights[i] = std::log((p.lambda + 1) / 2.0) - std::log(i + 1.0);
  p.weights /= p.weights.sum();
  p.mu_eff = 1.0 / p.weights.squaredNorm();
  p.c_sigma = (p.mu_eff + 2.0) / (nd + p.mu_eff + 5.0);
  p.d_sigma = 1.0 + 2.0 * std::max(0.0, std::sqrt((p.mu_eff - 1.0) / (nd + 1.0)) - 1.0) + p.c_sigma;
  p.c_c = (4.0 + p.mu_eff / nd) / (nd + 4.0 + 2.0 * p.mu_eff / nd);
  p.c_1 = 2.0 / ((nd + 1.3) * (nd + 1.3) + p.mu_eff);
  p.c_mu = std::min(1.0 - p.c_1, 2.0 * (p.mu_eff - 2.0 + 1.0 / p.mu_eff) / ((nd + 2.0) * (nd + 2.0) + p.mu_eff));
  p.chi_n = std::sqrt(nd) * (1.0 - 1.0 / (4.0 * nd) + 1.0 / (21.0 * nd * nd));
  return p;
}

namespace detail {

Options cmaes_options(const OptimizerSettings& settings, const std::string& method,
                      const std::vector<std::string>& extra) {
  std::vector<std::string> known = {"lambda", "sigma0", "tol_fun", "tol_x_relative", "max_condition", "f_target"};
  known.insert(known.end(), extra.begin(), extra.end());
  return Options(settings.options, method, known);
}

}  // namespace detail

namespace {

CmaesParams params_from_settings(const OptimizerSettings& settings, const std::string& method) {
  // Keys were checked by the caller (the variant knows its policy's keys too).
  const auto o = detail::Options::unchecked(settings.options, method);
  CmaesParams p = CmaesParams::defaults(static_cast<int>(settings.x0.size()), static_cast<int>(o.integer("lambda", 0)));
  p.sigma0 = o.number("sigma0", p.sigma0);
  p.tol_fun = o.number("tol_fun", p.tol_fun);
  p.tol_x_relative = o.number("tol_x_relative", p.tol_x_relative);
  p.max_condition = o.number("max_condition", p.max_condition);
  p.f_target = o.number("f_target", p.f_target);
  if (!(p.sigma0 > 0.0 && std::isfinite(p.sigma0)))
    throw std::invalid_argument(method + " options: 'sigma0' must be positive and finite");
  return p;
}

class Cmaes final : public Optimizer {
 public:
  Cmaes(const OptimizerSettings& settings, std::string name, std::unique_ptr<ConstraintPolicy> policy);

  std::string name() const override { return name_; }
  std::vector<Eigen::VectorXd> ask() override;
  void tell(const std::vector<Eigen::VectorXd>& candidates, const std::vector<Evaluation>& evaluations) override;
  std::vector<std::string> stop() const override;
  OptimizerResult result() const override;
  std::vector<std::pair<std::string, double>> diagnostics() const override;
  Eigen::VectorXd mean() const override { return box_.to_box(mean_); }
  Eigen::VectorXd standard_deviations() const override { return sigma_ * c_.diagonal().cwiseSqrt(); }
  json state() const override;
  void set_state(const json& state) override;

 private:
  int n() const { return p_.n; }
  int lambda() const { return p_.lambda; }
  /// Draws generation generation_ into z_, y_, candidates_ (a pure function of the state).
  void sample();
  void update_eigensystem();
  std::size_t history_length() const {
    return static_cast<std::size_t>(10 + (30 * p_.n + p_.lambda - 1) / p_.lambda);
  }

  const OptimizerSettings settings_;
  const std::string name_;
  const CmaesParams p_;
  const double tol_x_;
  const BoxTransform box_;
  const std::unique_ptr<ConstraintPolicy> policy_;

  // ---- search state (all of it goes into state()) ----
  Eigen::VectorXd mean_;     // genotype
  double sigma_ = 1.0;
  Eigen::MatrixXd c_;        // covariance (kept exactly symmetric by construction)
  Eigen::MatrixXd b_;        // eigenvectors of C (columns) at the last decomposition
  Eigen::VectorXd d_;        // square roots of its eigenvalues
  Eigen::VectorXd p_c_, p_sigma_;
  long generation_ = 0;
  long eigen_evaluations_ = 0;  // evaluation count at the last decomposition
  bool degenerate_ = false;     // C lost positive definiteness
  std::vector<double> best_history_;  // best ranking value per recent generation, oldest first
  std::vector<double> values_;        // ranking values of the last generation
  detail::EvaluationCounts counts_;
  detail::BestTracker best_;
  bool pending_ = false;

  // ---- generation buffers (recomputed by sample(); not state) ----
  Eigen::MatrixXd z_, y_;    // n × λ: z ~ N(0, I), y = B D z
  std::vector<Eigen::VectorXd> candidates_;
  std::vector<int> order_;
  Eigen::VectorXd genotype_, y_w_, z_w_, bz_w_;
};

Cmaes::Cmaes(const OptimizerSettings& settings, std::string name, std::unique_ptr<ConstraintPolicy> policy)
    : settings_((detail::validate_settings(settings, name), settings)),
      name_(std::move(name)),
      p_(params_from_settings(settings, name_)),
      tol_x_(p_.tol_x_relative * settings.initial_step.maxCoeff()),
      box_(settings.bounds),
      policy_(std::move(policy)) {
  if (!policy_) throw std::invalid_argument(name_ + ": no constraint policy");
  // A generation is evaluated whole or not at all (stop() reports the budget
  // before a generation that would exceed it): below λ evaluations the method
  // would evaluate nothing and have no best point to return.
  if (settings_.max_evaluations < lambda())
    throw std::invalid_argument(name_ + ": a budget of " + std::to_string(settings_.max_evaluations) +
                                " evaluations is below one generation (lambda = " + std::to_string(lambda()) +
                                "): nothing would be evaluated; give a budget of at least " +
                                std::to_string(lambda()) + " (or a smaller option 'lambda', >= 2)");
  const int nn = n();
  mean_ = box_.from_box(settings_.x0);
  sigma_ = p_.sigma0;
  c_ = settings_.initial_step.array().square().matrix().asDiagonal();
  b_ = Eigen::MatrixXd::Identity(nn, nn);
  d_ = settings_.initial_step;
  p_c_ = Eigen::VectorXd::Zero(nn);
  p_sigma_ = Eigen::VectorXd::Zero(nn);
  z_.resize(nn, lambda());
  y_.resize(nn, lambda());
  candidates_.assign(static_cast<std::size_t>(lambda()), Eigen::VectorXd(nn));
  order_.resize(static_cast<std::size_t>(lambda()));
  genotype_.resize(nn);
  y_w_.resize(nn);
  z_w_.resize(nn);
  bz_w_.resize(nn);
}

void Cmaes::sample() {
  for (int k = 0; k < lambda(); ++k) {
    Rng rng(candidate_seed(settings_.seed, static_cast<std::uint64_t>(generation_), static_cast<std::uint64_t>(k)));
    rng.fill_normal(z_.col(k));
  }
  y_.noalias() = b_ * (d_.asDiagonal() * z_);
  for (int k = 0; k < lambda(); ++k) {
    genotype_ = mean_ + sigma_ * y_.col(k);
    box_.to_box(genotype_, candidates_[static_cast<std::size_t>(k)]);
  }
}

std::vector<Eigen::VectorXd> Cmaes::ask() {
  if (!pending_) {
    sample();
    pending_ = true;
  }
  return candidates_;
}

void Cmaes::tell(const std::vector<Eigen::VectorXd>& candidates, const std::vector<Evaluation>& evaluations) {
  static const std::vector<Eigen::VectorXd> kNothingAsked;
  detail::validate_tell(name_, pending_ ? candidates_ : kNothingAsked, candidates, evaluations,
                        settings_.constraint_count);
  pending_ = false;
  for (std::size_t k = 0; k < evaluations.size(); ++k) {
    counts_.add(evaluations[k], settings_.constraint_count);
    best_.offer(candidates_[k], evaluations[k]);
  }
  policy_->rank_values(evaluations, values_);
  for (std::size_t k = 0; k < values_.size(); ++k)
    if (std::isnan(values_[k])) values_[k] = std::numeric_limits<double>::infinity();
  std::iota(order_.begin(), order_.end(), 0);
  std::stable_sort(order_.begin(), order_.end(), [&](int a, int b) {
    return values_[static_cast<std::size_t>(a)] < values_[static_cast<std::size_t>(b)];
  });

  // Recombination (c_m = 1) in genotype space.
  y_w_.setZero();
  z_w_.setZero();
  for (int i = 0; i < p_.mu; ++i) {
    y_w_.noalias() += p_.weights[i] * y_.col(order_[static_cast<std::size_t>(i)]);
    z_w_.noalias() += p_.weights[i] * z_.col(order_[static_cast<std::size_t>(i)]);
  }
  mean_.noalias() += sigma_ * y_w_;

  // Cumulation: C^(-1/2) y_w = B z_w while B and D are those that drew the samples.
  bz_w_.noalias() = b_ * z_w_;
  p_sigma_ = (1.0 - p_.c_sigma) * p_sigma_ + std::sqrt(p_.c_sigma * (2.0 - p_.c_sigma) * p_.mu_eff) * bz_w_;
  const double ps_norm = p_sigma_.norm();
  const double ps_unbias = std::sqrt(1.0 - std::pow(1.0 - p_.c_sigma, 2.0 * static_cast<double>(generation_ + 1)));
  const bool h_sigma = ps_norm / ps_unbias < (1.4 + 2.0 / (n() + 1.0)) * p_.chi_n;
  p_c_ = (1.0 - p_.c_c) * p_c_;
  if (h_sigma) p_c_.noalias() += std::sqrt(p_.c_c * (2.0 - p_.c_c) * p_.mu_eff) * y_w_;

  // Covariance: rank-one and rank-μ updates (Σ w = 1).
  const double delta_h = h_sigma ? 0.0 : p_.c_c * (2.0 - p_.c_c);
  c_ *= 1.0 + p_.c_1 * delta_h - p_.c_1 - p_.c_mu;
  c_.noalias() += p_.c_1 * p_c_ * p_c_.transpose();
  for (int i = 0; i < p_.mu; ++i) {
    const auto yi = y_.col(order_[static_cast<std::size_t>(i)]);
    c_.noalias() += (p_.c_mu * p_.weights[i]) * yi * yi.transpose();
  }
  sigma_ *= std::exp((p_.c_sigma / p_.d_sigma) * (ps_norm / p_.chi_n - 1.0));

  const double best_value = values_[static_cast<std::size_t>(order_[0])];
  best_history_.push_back(best_value);
  if (best_history_.size() > history_length()) best_history_.erase(best_history_.begin());
  ++generation_;

  // Lazy decomposition, O(n³) about every λ/((c_1 + c_μ) n 10) evaluations.
  if (static_cast<double>(counts_.evaluations - eigen_evaluations_) >=
      lambda() / ((p_.c_1 + p_.c_mu) * n() * 10.0)) {
    update_eigensystem();
  }
}

void Cmaes::update_eigensystem() {
  eigen_evaluations_ = counts_.evaluations;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(c_);
  if (eig.info() != Eigen::Success || !(eig.eigenvalues().minCoeff() > 0.0) || !eig.eigenvalues().allFinite()) {
    degenerate_ = true;
    return;
  }
  b_ = eig.eigenvectors();
  d_ = eig.eigenvalues().cwiseSqrt();
}

std::vector<std::string> Cmaes::stop() const {
  std::vector<std::string> reasons;
  if (counts_.evaluations + lambda() > settings_.max_evaluations) reasons.emplace_back("max_evaluations");
  if (best_.feasible() && best_.f() <= p_.f_target) reasons.emplace_back("f_target");
  if (generation_ == 0) return reasons;
  if (best_history_.size() >= history_length()) {
    const auto [lo, hi] = std::minmax_element(best_history_.begin(), best_history_.end());
    const auto [vlo, vhi] = std::minmax_element(values_.begin(), values_.end());
    if (*hi - *lo < p_.tol_fun && *vhi - *vlo < p_.tol_fun) reasons.emplace_back("tol_fun");
  }
  if (sigma_ * std::max(c_.diagonal().cwiseSqrt().maxCoeff(), p_c_.cwiseAbs().maxCoeff()) < tol_x_)
    reasons.emplace_back("tol_x");
  const double axis_ratio = d_.maxCoeff() / d_.minCoeff();
  if (degenerate_ || !(axis_ratio * axis_ratio <= p_.max_condition)) reasons.emplace_back("condition_number");
  // Adding a tenth of a standard deviation along one principal axis (cycling
  // through them) or a fifth along one coordinate no longer moves the mean.
  const int axis = static_cast<int>(generation_ % n());
  if (((mean_ + 0.1 * sigma_ * d_[axis] * b_.col(axis)).array() == mean_.array()).all())
    reasons.emplace_back("no_effect_axis");
  for (int i = 0; i < n(); ++i) {
    if (mean_[i] + 0.2 * sigma_ * std::sqrt(c_(i, i)) == mean_[i]) {
      reasons.emplace_back("no_effect_coordinate");
      break;
    }
  }
  return reasons;
}

OptimizerResult Cmaes::result() const {
  return detail::make_result(best_, counts_, generation_, stop());
}

std::vector<std::pair<std::string, double>> Cmaes::diagnostics() const {
  std::vector<std::pair<std::string, double>> out = {
      {"sigma", sigma_},
      {"axis_ratio", d_.maxCoeff() / d_.minCoeff()},
      {"min_std", sigma_ * c_.diagonal().cwiseSqrt().minCoeff()},
      {"max_std", sigma_ * c_.diagonal().cwiseSqrt().maxCoeff()}};
  for (auto& entry : policy_->diagnostics()) out.push_back(std::move(entry));
  return out;
}

json Cmaes::state() const {
  using detail::double_to_json;
  json history = json::array();
  for (double v : best_history_) history.push_back(double_to_json(v));
  json values = json::array();
  for (double v : values_) values.push_back(double_to_json(v));
  return {{"method", name_},
          {"n", n()},
          {"lambda", lambda()},
          {"mean", detail::vector_to_json(mean_)},
          {"sigma", double_to_json(sigma_)},
          {"C", detail::matrix_to_json(c_)},
          {"B", detail::matrix_to_json(b_)},
          {"D", detail::vector_to_json(d_)},
          {"p_c", detail::vector_to_json(p_c_)},
          {"p_sigma", detail::vector_to_json(p_sigma_)},
          {"generation", generation_},
          {"eigen_evaluations", eigen_evaluations_},
          {"degenerate", degenerate_},
          {"best_history", history},
          {"values", values},
          {"counts", counts_.to_json()},
          {"best", best_.to_json()},
          {"pending", pending_},
          {"policy", policy_->state()}};
}

void Cmaes::set_state(const json& state) {
  auto field = [&](const char* key) -> const json& { return detail::state_field(state, key, name_); };
  if (field("method") != name_)
    throw std::invalid_argument(name_ + " set_state: state of method " + field("method").dump());
  if (field("n").get<int>() != n() || field("lambda").get<int>() != lambda())
    throw std::invalid_argument(name_ + " set_state: state has n=" + field("n").dump() + ", lambda=" +
                                field("lambda").dump() + "; this optimizer has n=" + std::to_string(n()) +
                                ", lambda=" + std::to_string(lambda()));
  Eigen::VectorXd mean = detail::vector_from_json(field("mean"));
  Eigen::MatrixXd c = detail::matrix_from_json(field("C"));
  Eigen::MatrixXd b = detail::matrix_from_json(field("B"));
  Eigen::VectorXd d = detail::vector_from_json(field("D"));
  Eigen::VectorXd p_c = detail::vector_from_json(field("p_c"));
  Eigen::VectorXd p_sigma = detail::vector_from_json(field("p_sigma"));
  const auto nn = static_cast<Eigen::Index>(n());
  if (mean.size() != nn || c.rows() != nn || c.cols() != nn || b.rows() != nn || b.cols() != nn || d.size() != nn ||
      p_c.size() != nn || p_sigma.size() != nn)
    throw std::invalid_argument(name_ + " set_state: vector or matrix sizes do not match the dimension");
  mean_ = mean;
  c_ = c;
  b_ = b;
  d_ = d;
  p_c_ = p_c;
  p_sigma_ = p_sigma;
  sigma_ = detail::double_from_json(field("sigma"));
  generation_ = field("generation").get<long>();
  eigen_evaluations_ = field("eigen_evaluations").get<long>();
  degenerate_ = field("degenerate").get<bool>();
  best_history_.clear();
  for (const auto& v : field("best_history")) best_history_.push_back(detail::double_from_json(v));
  values_.clear();
  for (const auto& v : field("values")) values_.push_back(detail::double_from_json(v));
  counts_ = detail::EvaluationCounts::from_json(field("counts"));
  best_.from_json(field("best"));
  policy_->set_state(field("policy"));
  pending_ = field("pending").get<bool>();
  if (pending_) sample();  // the generation is a pure function of the state
}

}  // namespace

std::unique_ptr<Optimizer> make_cmaes(const OptimizerSettings& settings, const std::string& name,
                                      std::unique_ptr<ConstraintPolicy> policy) {
  return std::make_unique<Cmaes>(settings, name, std::move(policy));
}

std::unique_ptr<Optimizer> detail::make_cmaes_optimizer(const OptimizerSettings& settings) {
  cmaes_options(settings, "cmaes", {});
  return make_cmaes(settings, "cmaes", make_objective_policy());
}

std::unique_ptr<Optimizer> detail::make_cmaes_vanilla_optimizer(const OptimizerSettings& settings) {
  return make_cmaes(settings, "cmaes-vanilla", make_vanilla_penalty(settings));
}

std::unique_ptr<Optimizer> detail::make_cmaes_adaptive_optimizer(const OptimizerSettings& settings) {
  // The policy needs λ before the optimizer exists.
  const auto o = Options::unchecked(settings.options, "cmaes-adaptive");
  const int lambda = CmaesParams::defaults(static_cast<int>(settings.x0.size()), static_cast<int>(o.integer("lambda", 0))).lambda;
  return make_cmaes(settings, "cmaes-adaptive", make_adaptive_penalty(settings, lambda));
}

}  // namespace safeprio::optimize
