// Constraint policies of the (μ/μ_w, λ)-CMA-ES: what a generation is ranked on.
#include "cmaes_options.hpp"
#include "optimizer_common.hpp"
#include "safeprio/optimize/cmaes.hpp"

#include <cmath>
#include <stdexcept>

namespace safeprio::optimize {
namespace {

using nlohmann::json;

constexpr double kInf = std::numeric_limits<double>::infinity();

/// f when it is usable, else +inf (ranks last).
double usable_f(const Evaluation& e) { return (e.objective_evaluated && std::isfinite(e.f)) ? e.f : kInf; }

class ObjectivePolicy final : public ConstraintPolicy {
 public:
  void rank_values(const std::vector<Evaluation>& evaluations, std::vector<double>& out) override {
    out.resize(evaluations.size());
    for (std::size_t k = 0; k < evaluations.size(); ++k) out[k] = usable_f(evaluations[k]);
  }
};

class VanillaPenalty final : public ConstraintPolicy {
 public:
  VanillaPenalty(double weight, double offset) : weight_(weight), offset_(offset) {}

  void rank_values(const std::vector<Evaluation>& evaluations, std::vector<double>& out) override {
    out.resize(evaluations.size());
    for (std::size_t k = 0; k < evaluations.size(); ++k) {
      const Evaluation& e = evaluations[k];
      double penalty = 0.0;
      bool violated = false;
      for (double gj : e.g) {
        if (std::isnan(gj)) {
          penalty = kInf;
        } else if (gj > 0.0) {
          penalty += weight_ * gj * gj;
          violated = true;
        }
      }
      out[k] = usable_f(e) + penalty + (violated ? offset_ : 0.0);
    }
  }

 private:
  double weight_, offset_;
};

class AdaptivePenalty final : public ConstraintPolicy {
 public:
  AdaptivePenalty(int constraints, int dimension, int lambda, double epsilon, double initial_weight)
      : epsilon_(epsilon),
        dimension_(dimension),
        lambda_(lambda),
        weights_(Eigen::VectorXd::Constant(constraints, initial_weight)),
        feasible_share_(Eigen::MatrixXd::Zero(constraints, dimension + 2)) {}

  void rank_values(const std::vector<Evaluation>& evaluations, std::vector<double>& out) override {
    const Eigen::Index m = weights_.size();
    const auto k_count = static_cast<double>(evaluations.size());
    // Share of this generation feasible for each constraint (γ_i ≤ 1 ⇔ g_i ≤ 0).
    Eigen::VectorXd share = Eigen::VectorXd::Zero(m);
    for (const Evaluation& e : evaluations)
      for (Eigen::Index i = 0; i < m; ++i) share[i] += (e.g[static_cast<std::size_t>(i)] <= 0.0) ? 1.0 : 0.0;
    share /= k_count;
    feasible_share_.col(head_) = share;
    head_ = (head_ + 1) % feasible_share_.cols();
    filled_ = std::min<Eigen::Index>(filled_ + 1, feasible_share_.cols());
    // D: constraints not satisfied by every sample of the last n + 2 generations.
    int active = 0;
    for (Eigen::Index i = 0; i < m; ++i) {
      double mean_share = 0.0;
      for (Eigen::Index h = 0; h < filled_; ++h) mean_share += feasible_share_(i, h);
      active += (mean_share / static_cast<double>(filled_) < 1.0) ? 1 : 0;
    }
    p_target_ = active > 0 ? std::pow(1.0 / (lambda_ * static_cast<double>(dimension_)), 1.0 / active) : 0.0;
    for (Eigen::Index i = 0; i < m; ++i) weights_[i] *= std::exp(p_target_ - share[i]);

    out.resize(evaluations.size());
    for (std::size_t k = 0; k < evaluations.size(); ++k) {
      const Evaluation& e = evaluations[k];
      double penalty = 0.0;
      for (Eigen::Index i = 0; i < m; ++i) {
        const double g = e.g[static_cast<std::size_t>(i)];
        const double gamma = std::isnan(g) ? kInf : (g + epsilon_) / epsilon_;
        if (gamma > 0.0) penalty += weights_[i] * gamma * gamma;
      }
      out[k] = usable_f(e) + penalty;
    }
  }

  std::vector<std::pair<std::string, double>> diagnostics() const override {
    if (weights_.size() == 0) return {{"p_target", p_target_}};
    return {{"p_target", p_target_}, {"max_weight", weights_.maxCoeff()}, {"min_weight", weights_.minCoeff()}};
  }

  json state() const override {
    return {{"weights", detail::vector_to_json(weights_)},
            {"feasible_share", detail::matrix_to_json(feasible_share_)},
            {"head", head_},
            {"filled", filled_},
            {"p_target", detail::double_to_json(p_target_)}};
  }

  void set_state(const json& state) override {
    const std::string who = "cmaes-adaptive penalty";
    Eigen::VectorXd weights = detail::vector_from_json(detail::state_field(state, "weights", who));
    Eigen::MatrixXd share = detail::matrix_from_json(detail::state_field(state, "feasible_share", who));
    if (weights.size() != weights_.size() || (weights.size() > 0 && (share.rows() != feasible_share_.rows() ||
                                                                     share.cols() != feasible_share_.cols())))
      throw std::invalid_argument(who + " set_state: sizes do not match this problem");
    weights_ = weights;
    if (weights.size() > 0) feasible_share_ = share;
    head_ = detail::state_field(state, "head", who).get<Eigen::Index>();
    filled_ = detail::state_field(state, "filled", who).get<Eigen::Index>();
    p_target_ = detail::double_from_json(detail::state_field(state, "p_target", who));
  }

 private:
  double epsilon_;
  int dimension_;
  int lambda_;
  Eigen::VectorXd weights_;
  Eigen::MatrixXd feasible_share_;  // m × (n + 2) ring of per-generation feasible shares
  Eigen::Index head_ = 0;
  Eigen::Index filled_ = 0;
  double p_target_ = 0.0;
};

}  // namespace

std::unique_ptr<ConstraintPolicy> make_objective_policy() { return std::make_unique<ObjectivePolicy>(); }

std::unique_ptr<ConstraintPolicy> make_vanilla_penalty(const OptimizerSettings& settings) {
  const detail::Options o = detail::cmaes_options(settings, "cmaes-vanilla", {"penalty_weight", "violation_offset"});
  const double weight = o.number("penalty_weight", 1.0);
  const double offset = o.number("violation_offset", 100.0 * settings.constraint_count);
  if (!(weight > 0.0) || !(offset >= 0.0))
    throw std::invalid_argument("cmaes-vanilla options: 'penalty_weight' must be > 0 and 'violation_offset' >= 0");
  return std::make_unique<VanillaPenalty>(weight, offset);
}

std::unique_ptr<ConstraintPolicy> make_adaptive_penalty(const OptimizerSettings& settings, int lambda) {
  const detail::Options o = detail::cmaes_options(settings, "cmaes-adaptive", {"epsilon", "initial_weight"});
  const double epsilon = o.number("epsilon", 0.01);
  const double initial_weight = o.number("initial_weight", 100.0);
  if (!(epsilon > 0.0) || !(initial_weight > 0.0))
    throw std::invalid_argument("cmaes-adaptive options: 'epsilon' and 'initial_weight' must be > 0");
  return std::make_unique<AdaptivePenalty>(settings.constraint_count, static_cast<int>(settings.x0.size()), lambda,
                                           epsilon, initial_weight);
}

}  // namespace safeprio::optimize
