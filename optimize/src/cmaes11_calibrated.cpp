// "cmaes11-calibrated": the constrained (1+1)-CMA-ES ("cmaes11-constrained",
// Arnold & Hansen, GECCO 2012) after a short calibration of its initial step
// size on the feasibility rate around the feasible start.
//
// Why: the (1+1) adapts σ on feasible samples only (an infeasible sample
// changes only the Cholesky factor A). When the initial step is much larger
// than the feasible region around the start, most samples are infeasible, σ
// shrinks at the pace of the few feasible ones, and every infeasible sample
// deforms A along a constraint direction (on RB1, 88 % of the first 150
// samples are infeasible and the axis ratio of A reaches 400 by the end:
// docs/FIFTH_METHOD.md).
//
// The calibration is the classic choice of an initial step size by trial
// steps around the start (a bracketing search on σ, as in the step-size
// initialisation of pattern and evolution strategies), measured on the one
// quantity the (1+1) cannot adapt from: the fraction of feasible samples.
// Around x0 it draws blocks of samples x0 + σ · diag(initial_step) · z,
// z ~ N(0, I), and decides sequentially:
//   - ⌈feasible_target · block⌉ feasible samples in the block accept σ;
//   - block − ⌈feasible_target · block⌉ + 1 infeasible ones reject it: σ is
//     halved and a new block starts (at most max_halvings times; after that
//     the smallest σ is accepted).
// A sample that leaves the box is mirrored back into it at the faces it
// crosses (coordinate by coordinate, folding as often as needed), so every
// calibration sample is a point of the box at the spread σ. Mirroring rather
// than rejection: when the start lies on box faces the box says nothing about
// the feasible region's scale (RB1's start has 5 of its 15 coordinates on
// the upper bound 14, so only 1/32 of the unmirrored samples lie in the box;
// counting the others as infeasible drove σ down to the cap of 2^-10 within
// three evaluations). Each block is at most `block` samples, so the calibration
// costs at most (max_halvings + 1) · block evaluations, usually a few tens.
//
// The main run is then the plain (1+1) with σ0 = the accepted σ, A =
// diag(initial_step), started at the best feasible point seen so far (x0 or a
// better feasible calibration sample; its evaluation is told to the (1+1)
// without spending one). The (1+1) can grow σ again on successes, so a too
// small σ costs little; a too large one costs the infeasible samples above.
//
// The start must be feasible (it is rejected like the (1+1) rejects it) and
// the best is only ever replaced by a better feasible point, so the returned
// point is feasible in every run. Stop reasons: the budget, f_target, and the
// main run's own (tol_x, stall, degenerate covariance, box resampling
// exhausted), as for cmaes11-constrained.
#include "safeprio/optimize/cmaes11_calibrated.hpp"

#include "builtin_optimizers.hpp"
#include "cmaes11_family.hpp"
#include "safeprio/optimize/random.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace safeprio::optimize {

using nlohmann::json;

namespace {

constexpr const char* kName = "cmaes11-calibrated";
constexpr const char* kInner = "cmaes11-constrained";
// Calibration samples draw from candidate stream 1 of the run seed; the inner
// (1+1) draws from stream 0 (cmaes11_constrained.cpp), so the two never share
// a sample.
constexpr std::uint64_t kCalibrationStream = 1;

enum class Phase { kStart = 0, kCalibrating = 1, kMain = 2 };

}  // namespace

Cmaes11CalibrationParams Cmaes11CalibrationParams::from_settings(const OptimizerSettings& settings) {
  Cmaes11CalibrationParams p;
  json own;
  const std::vector<std::string> keys = {"sigma0", "calibration_block", "feasible_target", "max_halvings",
                                         "f_target"};
  detail::split_wrapper_options(settings.options, keys, own, p.inner_options);
  const detail::Options o(own, kName, keys);
  p.sigma0 = o.number("sigma0", p.sigma0);
  p.block = o.integer("calibration_block", p.block);
  p.feasible_target = o.number("feasible_target", p.feasible_target);
  p.max_halvings = o.integer("max_halvings", p.max_halvings);
  p.f_target = o.number("f_target", p.f_target);
  auto fail = [](const std::string& what) { throw std::invalid_argument(std::string(kName) + " options: " + what); };
  if (!(p.sigma0 > 0.0 && std::isfinite(p.sigma0))) fail("'sigma0' must be positive and finite");
  if (p.block < 1 || p.block > 1000000) fail("'calibration_block' must be an integer in [1, 1e6]");
  if (!(p.feasible_target > 0.0 && p.feasible_target <= 1.0)) fail("'feasible_target' must lie in (0, 1]");
  if (p.max_halvings < 0 || p.max_halvings > 60) fail("'max_halvings' must be an integer in [0, 60]");
  (void)detail::inner_cmaes11_params(settings, p.inner_options, kName);
  return p;
}

Eigen::VectorXd mirrored_into_box(Eigen::VectorXd y, const Bounds& bounds) {
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    const double lo = bounds.lower[i], width = bounds.upper[i] - lo;
    if (y[i] >= lo && y[i] <= bounds.upper[i]) continue;
    // The mirror images of the box along the axis repeat with period 2·width.
    double t = std::fmod(y[i] - lo, 2.0 * width);
    if (t < 0.0) t += 2.0 * width;
    if (t > width) t = 2.0 * width - t;
    y[i] = std::clamp(lo + t, lo, bounds.upper[i]);  // (round-off of lo + t)
  }
  return y;
}

long Cmaes11CalibrationParams::feasible_needed() const {
  const long k = static_cast<long>(std::ceil(feasible_target * static_cast<double>(block) - 1e-9));
  return std::max(1L, std::min(block, k));
}

namespace {

class Cmaes11Calibrated final : public detail::Cmaes11FamilyOptimizer {
 public:
  explicit Cmaes11Calibrated(const OptimizerSettings& settings)
      : settings_(settings),
        p_((detail::validate_settings(settings, kName), Cmaes11CalibrationParams::from_settings(settings))) {
    sigma_ = p_.sigma0;
    candidate_.assign(1, settings_.x0);
    z_ = Eigen::VectorXd::Zero(settings_.x0.size());
  }

  std::string name() const override { return kName; }

  std::vector<Eigen::VectorXd> ask() override;
  void tell(const std::vector<Eigen::VectorXd>& candidates, const std::vector<Evaluation>& evaluations) override;
  std::vector<std::string> stop() const override;
  OptimizerResult result() const override { return record_.result(stop()); }

  std::vector<std::pair<std::string, double>> diagnostics() const override;
  Eigen::VectorXd mean() const override { return phase_ == Phase::kMain ? inner_->mean() : settings_.x0; }
  Eigen::VectorXd standard_deviations() const override {
    return phase_ == Phase::kMain ? inner_->standard_deviations() : Eigen::VectorXd(sigma_ * settings_.initial_step);
  }

  json state() const override;
  void set_state(const json& state) override;

 private:
  int m() const { return settings_.constraint_count; }
  /// Counts one calibration sample and takes the block's decision, if any.
  void record(bool feasible);
  OptimizerSettings main_settings() const;
  /// Starts the (1+1) at the best feasible point with σ0 = sigma_.
  void start_main();

  const OptimizerSettings settings_;
  const Cmaes11CalibrationParams p_;

  // ---- search state (all in state()) ----
  Phase phase_ = Phase::kStart;
  double sigma_ = 1.0;          // σ under test; after the calibration, the main run's σ0
  long halvings_ = 0;
  long block_feasible_ = 0;     // of the current block
  long block_infeasible_ = 0;   // of the current block
  long draws_ = 0;              // calibration samples drawn (the seed's generation index)
  long main_start_ = 0;         // record_.counts.evaluations when the main run started
  Eigen::VectorXd main_x0_;     // where it started
  bool pending_ = false;        // a start or calibration candidate awaits tell()
  std::vector<Eigen::VectorXd> candidate_;
  detail::WrapperRecord record_;  // its best_evaluation is told to the main run
  std::unique_ptr<Optimizer> inner_;

  Eigen::VectorXd z_;  // workspace
};

std::vector<Eigen::VectorXd> Cmaes11Calibrated::ask() {
  if (phase_ == Phase::kMain) return inner_->ask();
  if (pending_) return candidate_;
  if (phase_ == Phase::kStart) {
    candidate_[0] = settings_.x0;  // the start is evaluated like any candidate
    pending_ = true;
    return candidate_;
  }
  Rng rng(candidate_seed(settings_.seed, static_cast<std::uint64_t>(draws_), kCalibrationStream));
  ++draws_;
  rng.fill_normal(z_);
  candidate_[0] = mirrored_into_box(settings_.x0 + sigma_ * settings_.initial_step.cwiseProduct(z_), settings_.bounds);
  pending_ = true;
  return candidate_;
}

void Cmaes11Calibrated::record(bool feasible) {
  (feasible ? block_feasible_ : block_infeasible_) += 1;
  if (block_feasible_ >= p_.feasible_needed()) {
    start_main();
  } else if (block_infeasible_ >= p_.infeasible_to_halve()) {
    if (halvings_ >= p_.max_halvings) {
      start_main();  // the smallest σ allowed
      return;
    }
    sigma_ *= 0.5;
    ++halvings_;
    block_feasible_ = 0;
    block_infeasible_ = 0;
  }
}

OptimizerSettings Cmaes11Calibrated::main_settings() const {
  OptimizerSettings s = settings_;
  s.x0 = main_x0_;
  // The main run's own budget: what is left plus the start evaluation it is told for free.
  s.max_evaluations = settings_.max_evaluations - main_start_ + 1;
  s.options = p_.inner_options;
  s.options["sigma0"] = sigma_;
  return s;
}

void Cmaes11Calibrated::start_main() {
  phase_ = Phase::kMain;
  main_start_ = record_.counts.evaluations;
  main_x0_ = record_.best.x();
  inner_ = make_optimizer(kInner, main_settings());
  const auto first = inner_->ask();  // the best feasible point, already evaluated
  inner_->tell(first, {record_.best_evaluation});
}

void Cmaes11Calibrated::tell(const std::vector<Eigen::VectorXd>& candidates,
                             const std::vector<Evaluation>& evaluations) {
  if (phase_ == Phase::kMain) {
    inner_->tell(candidates, evaluations);  // validates
  } else {
    static const std::vector<Eigen::VectorXd> kNothingAsked;
    detail::validate_tell(kName, pending_ ? candidate_ : kNothingAsked, candidates, evaluations, m());
  }
  const Evaluation& e = evaluations[0];
  const bool feasible = e.feasible() && e.objective_evaluated && std::isfinite(e.f);
  if (phase_ == Phase::kStart) {
    if (!e.feasible())
      throw std::invalid_argument(std::string(kName) + ": infeasible start: constraints " +
                                  detail::describe_violations(e) +
                                  " violated at x0; this method needs a feasible start point");
    if (!feasible) throw std::invalid_argument(std::string(kName) + ": the objective at the start x0 is not finite");
  }
  pending_ = false;
  record_.add(candidates[0], e, m());
  if (phase_ == Phase::kStart) {
    phase_ = Phase::kCalibrating;
  } else if (phase_ == Phase::kCalibrating) {
    record(feasible);
  }
}

std::vector<std::string> Cmaes11Calibrated::stop() const {
  std::vector<std::string> reasons = record_.stop(settings_.max_evaluations, p_.f_target);
  if (phase_ == Phase::kMain)
    for (const auto& reason : inner_->stop())
      if (reason != "max_evaluations") reasons.push_back(reason);
  return reasons;
}

std::vector<std::pair<std::string, double>> Cmaes11Calibrated::diagnostics() const {
  std::vector<std::pair<std::string, double>> d;
  if (phase_ == Phase::kMain) {
    d = inner_->diagnostics();
  } else {
    d = {{"sigma", sigma_}, {"axis_ratio", settings_.initial_step.maxCoeff() / settings_.initial_step.minCoeff()}};
  }
  d.emplace_back("calibrating", phase_ == Phase::kMain ? 0.0 : 1.0);
  d.emplace_back("calibration_halvings", static_cast<double>(halvings_));
  d.emplace_back("calibration_evaluations",
                 static_cast<double>(phase_ == Phase::kMain ? main_start_ : record_.counts.evaluations));
  d.emplace_back("calibrated_sigma", phase_ == Phase::kMain ? sigma_ : std::numeric_limits<double>::quiet_NaN());
  return d;
}

json Cmaes11Calibrated::state() const {
  using detail::double_to_json;
  using detail::vector_to_json;
  json out = {{"phase", static_cast<int>(phase_)},
              {"sigma", double_to_json(sigma_)},
              {"halvings", halvings_},
              {"block_feasible", block_feasible_},
              {"block_infeasible", block_infeasible_},
              {"draws", draws_},
              {"main_start", main_start_},
              {"main_x0", phase_ == Phase::kMain ? vector_to_json(main_x0_) : json(nullptr)},
              {"pending", pending_},
              {"candidate", vector_to_json(candidate_[0])},
              {"inner", phase_ == Phase::kMain ? inner_->state() : json(nullptr)}};
  record_.write_state(out, kName, settings_.x0.size(), m());
  return out;
}

void Cmaes11Calibrated::set_state(const json& state) {
  const std::string method(kName);
  auto field = [&](const char* key) -> const json& { return detail::state_field(state, key, method); };
  detail::check_state_header(state, method, settings_.x0.size(), m());
  const int phase = field("phase").get<int>();
  if (phase < 0 || phase > 2) throw std::invalid_argument(method + " set_state: 'phase' must be 0, 1 or 2");
  const Eigen::VectorXd candidate = detail::vector_from_json(field("candidate"));
  if (candidate.size() != settings_.x0.size())
    throw std::invalid_argument(method + " set_state: 'candidate' does not match the dimension");
  phase_ = static_cast<Phase>(phase);
  sigma_ = detail::double_from_json(field("sigma"));
  halvings_ = field("halvings").get<long>();
  block_feasible_ = field("block_feasible").get<long>();
  block_infeasible_ = field("block_infeasible").get<long>();
  draws_ = field("draws").get<long>();
  main_start_ = field("main_start").get<long>();
  pending_ = field("pending").get<bool>();
  candidate_[0] = candidate;
  record_.read_state(state, method);
  if (main_start_ < 0 || main_start_ > settings_.max_evaluations)
    throw std::invalid_argument(method + " set_state: 'main_start' out of range");
  inner_.reset();
  if (phase_ == Phase::kMain) {
    main_x0_ = detail::vector_from_json(field("main_x0"));
    if (main_x0_.size() != settings_.x0.size())
      throw std::invalid_argument(method + " set_state: 'main_x0' does not match the dimension");
    inner_ = make_optimizer(kInner, main_settings());
    inner_->set_state(field("inner"));
  }
}

}  // namespace

std::unique_ptr<Optimizer> detail::make_cmaes11_calibrated_optimizer(const OptimizerSettings& settings) {
  return std::make_unique<Cmaes11Calibrated>(settings);
}

}  // namespace safeprio::optimize
