// Safe exploration methods (docs/SAFE_LEARNING.md gives the design, the
// guarantees and the assumptions):
//
//   "safe-cmaes"  the plain Safe CMA-ES (Uchida et al., GECCO 2024): a
//                 (μ/μ_w, λ)-CMA-ES whose every sample is projected into the
//                 union of balls around the evaluated safe points, radius
//                 margin / L, with L the largest gradient norm of a GP mean
//                 fitted to each safety function in the coordinates of the
//                 search distribution; the CMA update uses the projected samples.
//   "safe-trust"  this project's method: the same safety screen on an
//                 elitist (1+λ)-CMA-ES (success-rule step size read on the
//                 children the screen kept as drawn, the best safe point as
//                 parent, as in the (1+1) methods the robot benchmarks
//                 favour), with (a) a Lipschitz estimate that is never below
//                 the largest slope observed between evaluated points, a
//                 lower bound on the true constant, (b) the Lipschitz
//                 certificate taken constraint by constraint (the whole set
//                 the bounds certify, not only the balls), (c) a trust
//                 radius that starts small and doubles after every generation
//                 without an unsafe evaluation (halves after one), the safe
//                 counterpart of cmaes11-calibrated's step-size calibration,
//                 and (d) GP length scales that follow the data (the grid
//                 shrinks with the median distance between the GP's points,
//                 so a window clustered onto a boundary is not flattened
//                 below the jitter, see gp_length_scales), (e) a calibrated
//                 GP upper confidence bound that certifies beyond the
//                 Lipschitz bound, constraint by constraint, and is
//                 withdrawn from a constraint while a violation of it is in
//                 the window (options "gp_bound", "gp_withdraw"), and (f)
//                 candidates chosen among more screened draws by a GP of the
//                 objective (option "select", 4); optionally (g) a
//                 directional certificate (an ellipsoid of gradients per
//                 constraint, option "directional", off by default) or (h)
//                 local Lipschitz constants per safe point, valid within a
//                 reach around it (option "local_lipschitz", off by default).
//
// Both evaluate with EvaluationMode::kMargins (each g_j the worst value the
// constraint reached, so a safe point's margin −g_j is known), start from the
// feasible x0 plus the known-safe points of option "safe_seeds", ask for
// several candidates per generation, and keep every random draw a function of
// (seed, generation, candidate) so results do not depend on threads, and the
// whole archive in state() so a resume continues bit for bit.
#include "builtin_optimizers.hpp"
#include "optimizer_common.hpp"
#include "safeprio/optimize/cmaes11_calibrated.hpp"
#include "safeprio/optimize/random.hpp"
#include "safeprio/optimize/safe_exploration.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace safeprio::optimize {

using nlohmann::json;

namespace {

constexpr const char* kSafeCmaes = "safe-cmaes";
constexpr const char* kSafeTrust = "safe-trust";

/// Tunables shared by both methods; options keys in brackets.
struct SafeParams {
  int lambda = 0;                ///< candidates per generation ["lambda"]
  double sigma0 = 1.0;           ///< initial σ in units of initial_step ["sigma0"]
  long window = 0;               ///< most recent points the GPs see, default 10·n ["window"]
  double initial_radius = 0.1;   ///< radius while no constraint has shown a slope, safe-trust 0.01 ["initial_radius"]
  double max_radius = 0.0;       ///< cap on every radius, default √n ["max_radius"]
  double trust_growth = 2.0;     ///< safe-trust: trust radius × this after a safe generation ["trust_growth"]
  double trust_shrink = 0.5;     ///< safe-trust: × this after an unsafe one ["trust_shrink"]
  bool gp_bound = true;  ///< safe-trust: the GP bound may extend the balls (1, default) or not (0) ["gp_bound"]
  bool gp_withdraw = true;  ///< safe-trust, gp_bound: a constraint violated within the last `window` evaluations is certified by its Lipschitz bound alone (1, default with gp_bound) ["gp_withdraw"]
  bool directional = false;  ///< safe-trust: the directional certificate tightens the Lipschitz one (1) or not (0, default) ["directional"]
  double directional_safety = 1.0;  ///< safe-trust: the ellipsoid of gradients widened by this factor ["directional_safety"]
  double unsafe_probability = 0.01;  ///< safe-trust: δ, the GP's chance of an unsafe evaluation in a run ["unsafe_probability"]
  bool local_lipschitz = false;  ///< safe-trust: local Lipschitz constants per safe point (1) or the global ones alone (0, default) ["local_lipschitz"]
  int local_neighbours = 0;  ///< safe-trust: k, the reach is local_reach × the distance to the k-th nearest data point, default n + 1 ["local_neighbours"]
  double local_reach = 2.0;  ///< safe-trust: the reach factor ["local_reach"]
  double local_floor = 0.1;  ///< safe-trust: a local constant is never below this fraction of the global one ["local_floor"]
  int select = 4;  ///< safe-trust: draws screened per candidate, the λ of lowest predicted objective kept (default 4; 1: off) ["select"]
  double ucb_beta = 0.0;  ///< safe-trust: β of the bound μ + β κ s, default Φ⁻¹(1 − δ / (max_evaluations · m)) ["ucb_beta"]
  std::vector<Eigen::VectorXd> seeds;  ///< known-safe points besides x0 ["safe_seeds"]
};

/// The upper-tail quantile of the standard normal: β with 1 − Φ(β) = tail,
/// tail in (0, 1/2], by bisection on erfc(β/√2)/2 = tail (to round-off;
/// called once per run; the tail is passed as such so that a tiny one does
/// not round away in 1 − tail).
double normal_upper_quantile(double tail) {
  double lo = 0.0, hi = 40.0;
  for (int i = 0; i < 200 && hi - lo > 1e-14; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (0.5 * std::erfc(mid / std::sqrt(2.0)) > tail) lo = mid;
    else hi = mid;
  }
  return 0.5 * (lo + hi);
}

SafeParams safe_params(const OptimizerSettings& s, const std::string& method, bool trust) {
  std::vector<std::string> known = {"lambda", "sigma0", "window", "initial_radius", "max_radius"};
  if (trust) known.insert(known.end(), {"trust_growth", "trust_shrink", "gp_bound", "gp_withdraw", "directional", "directional_safety", "unsafe_probability", "ucb_beta",
                                     "local_lipschitz", "local_neighbours", "local_reach", "local_floor", "select"});
  json numbers = s.options;  // every key but the list of seeds is a number
  if (numbers.is_object()) numbers.erase("safe_seeds");
  const detail::Options o(numbers, method, known);
  const int n = static_cast<int>(s.x0.size());
  SafeParams p;
  const int lambda_default =
      trust ? std::max(4, (4 + static_cast<int>(std::floor(3.0 * std::log(n)))) / 2)
            : 4 + static_cast<int>(std::floor(3.0 * std::log(n)));
  p.lambda = static_cast<int>(o.integer("lambda", lambda_default));
  p.sigma0 = o.number("sigma0", p.sigma0);
  p.window = o.integer("window", 10L * n);
  p.initial_radius = o.number("initial_radius", trust ? 0.01 : p.initial_radius);
  p.max_radius = o.number("max_radius", std::sqrt(static_cast<double>(n)));
  p.trust_growth = o.number("trust_growth", p.trust_growth);
  p.trust_shrink = o.number("trust_shrink", p.trust_shrink);
  const double gp_bound = o.number("gp_bound", trust ? 1.0 : 0.0);
  if (gp_bound != 0.0 && gp_bound != 1.0) throw std::invalid_argument(method + " options: 'gp_bound' must be 0 or 1");
  p.gp_bound = gp_bound == 1.0;
  const double gp_withdraw = o.number("gp_withdraw", gp_bound);
  if (gp_withdraw != 0.0 && gp_withdraw != 1.0) throw std::invalid_argument(method + " options: 'gp_withdraw' must be 0 or 1");
  p.gp_withdraw = gp_withdraw == 1.0;
  if (p.gp_withdraw && !p.gp_bound) throw std::invalid_argument(method + " options: 'gp_withdraw' needs 'gp_bound: 1'");
  const double directional = o.number("directional", 0.0);
  if (directional != 0.0 && directional != 1.0) throw std::invalid_argument(method + " options: 'directional' must be 0 or 1");
  p.directional = directional == 1.0;
  p.directional_safety = o.number("directional_safety", p.directional_safety);
  const double local = o.number("local_lipschitz", 0.0);
  if (local != 0.0 && local != 1.0) throw std::invalid_argument(method + " options: 'local_lipschitz' must be 0 or 1");
  p.local_lipschitz = local == 1.0;
  if (p.local_lipschitz && p.directional)
    throw std::invalid_argument(method + " options: 'local_lipschitz' and 'directional' cannot be combined");
  p.local_neighbours = static_cast<int>(o.integer("local_neighbours", n + 1));
  p.local_reach = o.number("local_reach", p.local_reach);
  p.local_floor = o.number("local_floor", p.local_floor);
  p.select = trust ? static_cast<int>(o.integer("select", p.select)) : 1;
  if (p.select < 1 || p.select > 1000) throw std::invalid_argument(method + " options: 'select' must be an integer in [1, 1000]");
  p.unsafe_probability = o.number("unsafe_probability", p.unsafe_probability);
  if (!(p.unsafe_probability > 0.0 && p.unsafe_probability < 1.0))
    throw std::invalid_argument(method + " options: 'unsafe_probability' must lie in (0, 1)");
  p.ucb_beta = o.number("ucb_beta", normal_upper_quantile(p.unsafe_probability / (static_cast<double>(std::max(1L, s.max_evaluations)) *
                                                              std::max(1, s.constraint_count))));
  auto fail = [&](const std::string& what) { throw std::invalid_argument(method + " options: " + what); };
  auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  if (p.lambda < 2 || p.lambda > 10000) fail("'lambda' must be an integer in [2, 10000]");
  if (!positive(p.sigma0)) fail("'sigma0' must be positive and finite");
  if (p.window < 2 || p.window > 100000) fail("'window' must be an integer in [2, 100000]");
  if (!positive(p.initial_radius)) fail("'initial_radius' must be positive and finite");
  if (!positive(p.max_radius)) fail("'max_radius' must be positive and finite");
  if (!(p.directional_safety >= 1.0 && std::isfinite(p.directional_safety))) fail("'directional_safety' must be finite and >= 1");
  if (p.local_neighbours < 1 || p.local_neighbours > 100000) fail("'local_neighbours' must be an integer in [1, 100000]");
  if (!(p.local_reach >= 1.0 && std::isfinite(p.local_reach))) fail("'local_reach' must be finite and >= 1");
  if (!(p.local_floor > 0.0 && p.local_floor <= 1.0)) fail("'local_floor' must lie in (0, 1]");
  if (!(p.trust_growth >= 1.0 && std::isfinite(p.trust_growth))) fail("'trust_growth' must be finite and >= 1");
  if (!(p.trust_shrink > 0.0 && p.trust_shrink <= 1.0)) fail("'trust_shrink' must lie in (0, 1]");
  if (!(p.ucb_beta >= 0.0 && std::isfinite(p.ucb_beta))) fail("'ucb_beta' must be finite and >= 0");
  if (const auto it = s.options.find("safe_seeds"); it != s.options.end()) {
    if (!it->is_array()) fail("'safe_seeds' must be an array of parameter vectors");
    for (std::size_t k = 0; k < it->size(); ++k) {
      const std::string where = "'safe_seeds'[" + std::to_string(k) + "]";
      const json& v = (*it)[k];
      if (!v.is_array() || static_cast<int>(v.size()) != n)
        fail(where + " must be an array of " + std::to_string(n) + " numbers");
      Eigen::VectorXd x(n);
      for (int i = 0; i < n; ++i) {
        if (!v[static_cast<std::size_t>(i)].is_number()) fail(where + " must be an array of numbers");
        x[i] = v[static_cast<std::size_t>(i)].get<double>();
      }
      if (!x.allFinite() || !s.bounds.contains(x)) fail(where + " lies outside the box");
      p.seeds.push_back(x);
    }
  }
  return p;
}

/// The largest observed slope of one constraint between a safe point a and
/// any other b: |y_b − y_a| / d_ab, towards an unsafe b the rise
/// max(0, y_b − y_a) only (a stopped rollout's value is a lower bound on its
/// violation). A lower bound on the true Lipschitz constant; 0 when nothing
/// varied.
double observed_slope(const Eigen::MatrixXd& distances, const Eigen::VectorXd& y, const std::vector<bool>& safe) {
  double l = 0.0;
  const Eigen::Index count = y.size();
  for (Eigen::Index a = 0; a < count; ++a) {
    if (!safe[static_cast<std::size_t>(a)]) continue;
    for (Eigen::Index b = 0; b < count; ++b) {
      const bool b_safe = safe[static_cast<std::size_t>(b)];
      if (b == a || (b_safe && b < a)) continue;
      const double d = distances(a, b);
      if (!(d > 0.0)) continue;
      l = std::max(l, (b_safe ? std::abs(y[b] - y[a]) : std::max(0.0, y[b] - y[a])) / d);
    }
  }
  return l;
}

/// One evaluated point of the archive.
struct Point {
  Eigen::VectorXd x;
  Evaluation e;
  bool safe = false;  ///< !e.unsafe(): every margin known and >= 0
};

/// The safety screen of one generation: in the distribution's coordinates
/// u = T⁻¹ (x − c), a GP per constraint over the recent points, its Lipschitz
/// estimate, and the balls around every safe point.
struct SafetyModel {
  Eigen::VectorXd center;
  Eigen::MatrixXd t, t_inv;
  Eigen::VectorXd lipschitz;  ///< per constraint; 0: no slope seen (ignored)
  std::vector<SafeBall> balls;
  Eigen::MatrixXd margins;  ///< ball b's centre's margins max(0, −g_j), one row per ball
  double mean_radius = 0.0;
  std::vector<std::shared_ptr<const GpCorrelation>> correlations;  ///< one per length scale, shared by the GPs
  std::vector<GaussianProcess> gps;  ///< one per constraint with a slope
  std::vector<int> gp_correlation;   ///< GP → its entry of `correlations`
  std::vector<double> gp_inflation;  ///< GP → κ >= 1, its leave-one-out calibration of s (safe-trust)
  std::vector<int> gp_of;            ///< constraint j → its GP, −1: none (constant so far)
  std::vector<bool> gp_withdrawn;    ///< constraint j → one of the last `window` evaluations violated it (safe-trust, gp_withdraw)
  std::vector<DirectionalBound> directions;  ///< per constraint (safe-trust, directional); empty: none
  std::shared_ptr<const DirectionalCertificate> certificate;  ///< the balls, margins, L and directions
  bool local = false;  ///< safe-trust, local_lipschitz: `local_constants` certify too
  LocalLipschitz local_constants;  ///< per ball; reach 0: none
  /// The Lipschitz certificate of v, with the local constants when there are.
  bool certified(const Eigen::VectorXd& v) const {
    return local ? local_lipschitz_certified(v, balls, margins, lipschitz, local_constants) : certificate->certified(v);
  }
};

// Common part: archive, seeds, screening, bookkeeping, state.
class SafeSearch : public Optimizer {
 public:
  SafeSearch(const OptimizerSettings& settings, std::string name, bool trust)
      : settings_((detail::validate_settings(settings, name), settings)),
        name_(std::move(name)),
        p_(safe_params(settings, name_, trust)),
        scale_(settings.initial_step) {}

  std::string name() const override { return name_; }
  EvaluationMode evaluation_mode() const override { return EvaluationMode::kMargins; }
  bool needs_feasible_start() const override { return true; }

  std::vector<Eigen::VectorXd> ask() override {
    if (!pending_) {
      candidates_.clear();
      const long left = settings_.max_evaluations - counts_.evaluations;
      if (archive_.empty()) {
        candidates_.push_back(settings_.x0);
        for (const auto& s : p_.seeds)
          if (static_cast<long>(candidates_.size()) < left) candidates_.push_back(s);
      } else {
        propose(static_cast<int>(std::min<long>(p_.lambda, left)));
      }
      pending_ = true;
    }
    return candidates_;
  }

  void tell(const std::vector<Eigen::VectorXd>& candidates, const std::vector<Evaluation>& evaluations) override {
    static const std::vector<Eigen::VectorXd> kNothing;
    detail::validate_tell(name_, pending_ ? candidates_ : kNothing, candidates, evaluations, m());
    const bool seeding = archive_.empty();
    if (seeding && (evaluations[0].unsafe() || !evaluations[0].objective_evaluated || !std::isfinite(evaluations[0].f)))
      throw std::invalid_argument(name_ + ": infeasible start: constraints " + detail::describe_violations(evaluations[0]) +
                                  " violated at x0; this method needs a feasible start point");
    pending_ = false;
    last_unsafe_ = 0;
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      Point point{candidates[k], evaluations[k], !evaluations[k].unsafe()};
      last_unsafe_ += point.safe ? 0 : 1;
      counts_.add(point.e, m());
      best_.offer(point.x, point.e);
      archive_.push_back(std::move(point));
    }
    ++iterations_;
    if (seeding) {
      start();
    } else {
      update(archive_.size() - candidates.size());
    }
  }

  std::vector<std::string> stop() const override {
    std::vector<std::string> reasons;
    if (counts_.evaluations >= settings_.max_evaluations) reasons.emplace_back("max_evaluations");
    if (!std::isfinite(sigma_) || sigma_ <= 0.0) reasons.emplace_back("degenerate_sigma");
    return reasons;
  }
  OptimizerResult result() const override { return detail::make_result(best_, counts_, iterations_, stop()); }

  std::vector<std::pair<std::string, double>> diagnostics() const override {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(c_, Eigen::EigenvaluesOnly);
    const double ratio = std::sqrt(eig.eigenvalues().maxCoeff() / std::max(1e-300, eig.eigenvalues().minCoeff()));
    return {{"sigma", sigma_},
            {"axis_ratio", ratio},
            {"lipschitz_max", last_lipschitz_},
            {"mean_radius", last_radius_},
            {"projected", static_cast<double>(last_projected_)},
            {"unsafe_in_generation", static_cast<double>(last_unsafe_)}};
  }
  Eigen::VectorXd standard_deviations() const override {
    return sigma_ * scale_.cwiseProduct(c_.diagonal().cwiseSqrt());
  }

  json state() const override {
    using detail::double_to_json;
    json archive = json::array();
    for (const auto& p : archive_)
      archive.push_back({{"x", detail::vector_to_json(p.x)}, {"e", detail::evaluation_to_json(p.e)}});
    json candidates = json::array();
    for (const auto& x : candidates_) candidates.push_back(detail::vector_to_json(x));
    json out = {{"method", name_},
                {"n", settings_.x0.size()},
                {"m", m()},
                {"archive", archive},
                {"pending", pending_},
                {"candidates", candidates},
                {"sigma", double_to_json(sigma_)},
                {"c", detail::matrix_to_json(c_)},
                {"generation", generation_},
                {"iterations", iterations_},
                {"counts", counts_.to_json()},
                {"best", best_.to_json()},
                {"last", {double_to_json(last_lipschitz_), double_to_json(last_radius_), last_projected_, last_unsafe_}},
                {"own", own_state()}};
    return out;
  }

  void set_state(const json& state) override {
    auto field = [&](const char* key) -> const json& { return detail::state_field(state, key, name_); };
    detail::check_state_header(state, name_, settings_.x0.size(), m());
    const long n = settings_.x0.size();
    auto vector_n = [&](const json& j, const char* what) {
      Eigen::VectorXd v = detail::vector_from_json(j);
      if (v.size() != n) throw std::invalid_argument(name_ + " set_state: '" + what + "' does not match the dimension");
      return v;
    };
    archive_.clear();
    for (const auto& p : field("archive")) {
      Point point{vector_n(p.at("x"), "archive"), detail::evaluation_from_json(p.at("e"), name_), false};
      point.safe = !point.e.unsafe();
      archive_.push_back(std::move(point));
    }
    candidates_.clear();
    for (const auto& x : field("candidates")) candidates_.push_back(vector_n(x, "candidates"));
    pending_ = field("pending").get<bool>();
    sigma_ = detail::double_from_json(field("sigma"));
    c_ = detail::matrix_from_json(field("c"));
    if (c_.rows() != n || c_.cols() != n) throw std::invalid_argument(name_ + " set_state: 'c' must be n × n");
    generation_ = field("generation").get<long>();
    iterations_ = field("iterations").get<long>();
    counts_ = detail::EvaluationCounts::from_json(field("counts"));
    best_.from_json(field("best"));
    const json& last = field("last");
    last_lipschitz_ = detail::double_from_json(last.at(0));
    last_radius_ = detail::double_from_json(last.at(1));
    last_projected_ = last.at(2).get<int>();
    last_unsafe_ = last.at(3).get<int>();
    set_own_state(field("own"));
  }

 protected:
  int n() const { return static_cast<int>(settings_.x0.size()); }
  int m() const { return settings_.constraint_count; }

  /// After the seeds were evaluated: set up the search distribution.
  virtual void start() = 0;
  /// Fills candidates_ with `count` screened candidates of generation generation_.
  virtual void propose(int count) = 0;
  /// After the candidates from archive_[first] on were evaluated.
  virtual void update(std::size_t first) = 0;
  virtual json own_state() const = 0;
  virtual void set_own_state(const json& state) = 0;
  /// The Lipschitz estimate also bounds itself below by observed slopes.
  virtual bool empirical_slopes() const { return false; }
  /// GP prior mean and signal variance by maximum likelihood (else the data's
  /// mean and variance, the baseline's choice).
  virtual bool maximum_likelihood_gp() const { return false; }
  /// The Lipschitz bounds are tightened by directional ones (fit_directional_bound).
  virtual bool directional_certificate() const { return false; }
  /// Local Lipschitz constants around the safe points of the GP data.
  virtual bool local_certificate() const { return false; }
  /// The GPs' length scales follow the data's spread (gp_length_scales), not
  /// only the start's unit step.
  virtual bool data_length_scales() const { return false; }
  /// The GP bound of a constraint that one of the last `window` evaluations violated is withdrawn (gp_withdraw).
  virtual bool withdraws_gp_bounds() const { return false; }
  /// Cap on the radius of every ball in u-units.
  virtual double radius_cap() const { return p_.max_radius; }

  /// The largest slope of constraint j observed between a safe point of the
  /// archive and any other (u-coordinates of `model`; towards an unsafe
  /// point the rise only): 0 when it never varied.
  double archive_slope(int j, const SafetyModel& model) const {
    std::vector<const Point*> points;
    for (const auto& p : archive_)
      if (std::isfinite(p.e.g[static_cast<std::size_t>(j)])) points.push_back(&p);
    Eigen::MatrixXd u(static_cast<Eigen::Index>(points.size()), n());
    Eigen::VectorXd y(u.rows());
    std::vector<bool> safe;
    for (std::size_t i = 0; i < points.size(); ++i) {
      u.row(static_cast<Eigen::Index>(i)) = (model.t_inv * (points[i]->x - model.center)).transpose();
      y[static_cast<Eigen::Index>(i)] = points[i]->e.g[static_cast<std::size_t>(j)];
      safe.push_back(points[i]->safe);
    }
    return observed_slope(pairwise_distances(u), y, safe);
  }

  /// The best safe evaluated point (the start at least).
  const Point& best_safe() const {
    const Point* best = nullptr;
    for (const auto& p : archive_)
      if (p.safe && p.e.objective_evaluated && std::isfinite(p.e.f) && (!best || p.e.f < best->e.f)) best = &p;
    return *best;  // x0 is safe (tell() checks it)
  }

  /// The screen for x = center + T u; `probes` (u-space) join the archive's
  /// recent points in the Lipschitz estimate.
  SafetyModel safety_model(const Eigen::VectorXd& center, const Eigen::MatrixXd& t,
                           const std::vector<Eigen::VectorXd>& probes) const;
  /// x (in the box) projected into the model's safe balls, kept in the box;
  /// `projected` is set when it moved.
  virtual Eigen::VectorXd screen(const SafetyModel& model, const Eigen::VectorXd& x, bool& projected) const;
  /// x = center + T u, clamped into the box (against round-off).
  Eigen::VectorXd from_u(const SafetyModel& model, const Eigen::VectorXd& u) const {
    const Eigen::VectorXd out = model.center + model.t * u;
    return out.cwiseMax(settings_.bounds.lower).cwiseMin(settings_.bounds.upper);
  }
  /// Draw k of this generation: z ~ N(0, I).
  Eigen::VectorXd draw(int k) const {
    Rng rng(candidate_seed(settings_.seed, static_cast<std::uint64_t>(generation_), static_cast<std::uint64_t>(k)));
    Eigen::VectorXd z(n());
    rng.fill_normal(z);
    return z;
  }
  /// Fills candidates_ with screened x = mirror(center + T z_k), k < count;
  /// the safety model's coordinates are u = M⁻¹ (x − center).
  void propose_around(const Eigen::VectorXd& center, const Eigen::MatrixXd& t, const Eigen::MatrixXd& model_t,
                      int count, int select = 1);
  std::vector<int> chosen_;  // the draws the candidates came from (select > 1: not 0, 1, ...)

  const OptimizerSettings settings_;
  const std::string name_;
  const SafeParams p_;
  const Eigen::VectorXd scale_;  // initial_step: the coordinates' units

  std::vector<Point> archive_;
  std::vector<Eigen::VectorXd> candidates_;
  bool pending_ = false;
  double sigma_ = 1.0;
  Eigen::MatrixXd c_;  // covariance in scaled coordinates (x / initial_step)
  long generation_ = 0;
  long iterations_ = 0;
  detail::EvaluationCounts counts_;
  detail::BestTracker best_;
  double last_lipschitz_ = std::numeric_limits<double>::quiet_NaN();
  double last_radius_ = std::numeric_limits<double>::quiet_NaN();
  int last_projected_ = 0;
  int last_unsafe_ = 0;
};

SafetyModel SafeSearch::safety_model(const Eigen::VectorXd& center, const Eigen::MatrixXd& t,
                                     const std::vector<Eigen::VectorXd>& probes) const {
  SafetyModel model;
  model.center = center;
  model.t = t;
  model.t_inv = t.inverse();
  // The GP data: the most recent `window` points whose margins are all finite.
  std::vector<const Point*> data;
  std::vector<bool> in_data(archive_.size(), false);  // per archive point
  for (std::size_t k = archive_.size(); k-- > 0 && static_cast<long>(data.size()) < p_.window;) {
    bool finite = true;
    for (double g : archive_[k].e.g) finite = finite && std::isfinite(g);
    if (!finite) continue;
    data.push_back(&archive_[k]);
    in_data[k] = true;
  }
  std::reverse(data.begin(), data.end());
  const Eigen::Index count = static_cast<Eigen::Index>(data.size());
  Eigen::MatrixXd u(count, n());
  for (Eigen::Index i = 0; i < count; ++i)
    u.row(i) = (model.t_inv * (data[static_cast<std::size_t>(i)]->x - center)).transpose();
  std::vector<bool> data_safe(static_cast<std::size_t>(count));
  for (Eigen::Index i = 0; i < count; ++i) data_safe[static_cast<std::size_t>(i)] = data[static_cast<std::size_t>(i)]->safe;
  std::vector<Eigen::VectorXd> at = probes;
  for (Eigen::Index i = 0; i < count; ++i) at.push_back(u.row(i).transpose());

  model.lipschitz = Eigen::VectorXd::Zero(m());
  model.gp_of.assign(static_cast<std::size_t>(m()), -1);
  // A constraint that an executed evaluation of the window violated: its GP
  // bound missed a point of its own data and is not trusted while that point
  // is in the window (gp_withdraw). A diverged rollout (values not finite,
  // so not in the data) violates every constraint.
  model.gp_withdrawn.assign(static_cast<std::size_t>(m()), false);
  if (withdraws_gp_bounds()) {
    long seen = 0;
    for (std::size_t k = archive_.size(); k-- > 0 && seen < p_.window; ++seen) {
      const Point& p = archive_[k];
      if (p.safe || p.e.g.size() != static_cast<std::size_t>(m())) continue;
      for (int j = 0; j < m(); ++j)
        if (!(p.e.g[static_cast<std::size_t>(j)] <= 0.0)) model.gp_withdrawn[static_cast<std::size_t>(j)] = true;
    }
  }
  const double root_n = std::sqrt(static_cast<double>(n()));
  // Pairwise distances of the data, for the observed slopes of every
  // constraint and safe-trust's length scales.
  Eigen::MatrixXd distances;
  if (empirical_slopes() || data_length_scales()) distances = pairwise_distances(u);
  // Length scales (u-units) tried by marginal likelihood; the correlation
  // matrix depends on the points only, so one factorization per length
  // scale serves every constraint.
  const std::vector<double> scales =
      data_length_scales() ? gp_length_scales(distances, root_n) : std::vector<double>{0.5 * root_n, root_n, 2.0 * root_n};
  if (count >= 2)
    for (const double scale : scales) {
      try {
        model.correlations.push_back(std::make_shared<const GpCorrelation>(u, scale, 1e-8));
      } catch (const std::invalid_argument&) {
      }
    }
  std::vector<Eigen::VectorXd> inverse_diagonals(model.correlations.size());
  Eigen::VectorXd y(count);
  GaussianProcess gp, candidate;
  const bool local_on = local_certificate();
  Eigen::MatrixXd gradient_norms, values;
  if (local_on) {
    gradient_norms = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(at.size()), m());
    values.resize(count, m());
  }
  for (int j = 0; j < m(); ++j) {
    for (Eigen::Index i = 0; i < count; ++i) y[i] = data[static_cast<std::size_t>(i)]->e.g[static_cast<std::size_t>(j)];
    if (local_on) values.col(j) = y;
    if (count < 2) continue;
    const double mean = y.mean();
    const double variance = (y.array() - mean).square().mean();
    if (!(variance > 1e-24 * (1.0 + mean * mean))) {
      // Constant over the window. A constraint that never varied has shown
      // no slope and is judged by its value at the best point; one that did
      // vary earlier has a slope the window no longer resolves (a run
      // converged onto its boundary: values within round-off of each
      // other), and keeps the largest slope observed over the whole archive.
      if (empirical_slopes()) model.lipschitz[j] = archive_slope(j, model);
      continue;
    }
    double best_ll = -std::numeric_limits<double>::infinity();
    int best_correlation = -1;
    for (std::size_t c = 0; c < model.correlations.size(); ++c) {
      try {
        if (maximum_likelihood_gp())
          candidate.fit_max_likelihood(model.correlations[c], y);
        else
          candidate.fit(model.correlations[c], y, variance, mean);
      } catch (const std::invalid_argument&) {
        continue;
      }
      if (candidate.log_marginal_likelihood() > best_ll) {
        best_ll = candidate.log_marginal_likelihood();
        best_correlation = static_cast<int>(c);
        gp = candidate;
      }
    }
    if (!std::isfinite(best_ll)) continue;
    double l = 0.0;
    Eigen::MatrixXd gradients;
    if (local_on) {
      // The gradient norms per point, for the local constants too.
      for (std::size_t k = 0; k < at.size(); ++k) {
        gradient_norms(static_cast<Eigen::Index>(k), j) = gp.mean_gradient(at[k]).norm();
        l = std::max(l, gradient_norms(static_cast<Eigen::Index>(k), j));
      }
    } else if (directional_certificate()) {
      // The GP mean's gradients, kept as evidence of the directions (their
      // largest norm is lipschitz_estimate's, computed the same way).
      gradients.resize(static_cast<Eigen::Index>(at.size()), n());
      for (std::size_t k = 0; k < at.size(); ++k) {
        gradients.row(static_cast<Eigen::Index>(k)) = gp.mean_gradient(at[k]).transpose();
        l = std::max(l, gradients.row(static_cast<Eigen::Index>(k)).norm());
      }
    } else {
      l = lipschitz_estimate(gp, at);
    }
    // Observed slopes between a safe point and any other: lower bounds on the true constant.
    if (empirical_slopes()) l = std::max(l, observed_slope(distances, y, data_safe));
    model.lipschitz[j] = l;
    // The directional bound needs data that span every direction (n + 1 points at least).
    if (directional_certificate() && gradients.rows() > 0 && count > n()) {
      if (model.directions.empty()) model.directions.resize(static_cast<std::size_t>(m()));
      DirectionalBound& bound = model.directions[static_cast<std::size_t>(j)];
      bound = fit_directional_bound(gradients, u, y, data_safe);
      bound.root *= p_.directional_safety;
    }
    model.gp_of[static_cast<std::size_t>(j)] = static_cast<int>(model.gps.size());
    model.gps.push_back(gp);
    model.gp_correlation.push_back(best_correlation);
    double inflation = 1.0;
    if (maximum_likelihood_gp() && p_.gp_bound) {
      // Leave-one-out coverage: the bound μ + β κ s must have covered every
      // data point predicted from the others, κ = max(1, max_i |z_i| / β)
      // with z_i the standardized LOO residuals.
      auto& diagonal = inverse_diagonals[static_cast<std::size_t>(best_correlation)];
      if (diagonal.size() == 0) diagonal = model.correlations[static_cast<std::size_t>(best_correlation)]->inverse_diagonal();
      const Eigen::VectorXd z = gp.loo_standardized_residuals(diagonal);
      if (p_.ucb_beta > 0.0) inflation = std::max(1.0, z.cwiseAbs().maxCoeff() / p_.ucb_beta);
    }
    model.gp_inflation.push_back(inflation);
  }
  const double cap = radius_cap();
  const bool any_slope = (model.lipschitz.array() > 0.0).any();
  double sum = 0.0;
  long safe_count = 0;
  for (const auto& p : archive_) safe_count += p.safe ? 1 : 0;
  model.margins.resize(safe_count, m());
  for (const auto& p : archive_) {
    if (!p.safe) continue;
    for (int j = 0; j < m(); ++j)
      model.margins(static_cast<Eigen::Index>(model.balls.size()), j) = std::max(0.0, -p.e.g[static_cast<std::size_t>(j)]);
    double r = any_slope ? cap : std::min(cap, p_.initial_radius);
    for (int j = 0; j < m(); ++j)
      if (model.lipschitz[j] > 0.0) r = std::min(r, std::max(0.0, -p.e.g[static_cast<std::size_t>(j)]) / model.lipschitz[j]);
    model.balls.push_back({model.t_inv * (p.x - center), r});
    sum += r;
  }
  if (local_on && count > 0) {
    // Local constants for the balls around the safe points of the GP data
    // (elsewhere there is no evidence nearby): the data, the balls' centres
    // and the gradient points, all in u-space.
    std::vector<SafeBall> near_balls;
    std::vector<Eigen::Index> near_index;
    Eigen::Index ball = 0;  // the balls are the safe archive points, in order
    for (std::size_t k = 0; k < archive_.size(); ++k) {
      if (!archive_[k].safe) continue;
      if (in_data[k]) {
        near_balls.push_back(model.balls[static_cast<std::size_t>(ball)]);
        near_index.push_back(ball);
      }
      ++ball;
    }
    Eigen::MatrixXd near_margins(static_cast<Eigen::Index>(near_index.size()), m());
    for (std::size_t b = 0; b < near_index.size(); ++b) near_margins.row(static_cast<Eigen::Index>(b)) = model.margins.row(near_index[b]);
    Eigen::MatrixXd gradient_points(static_cast<Eigen::Index>(at.size()), n());
    for (std::size_t k = 0; k < at.size(); ++k) gradient_points.row(static_cast<Eigen::Index>(k)) = at[k].transpose();
    const LocalLipschitz near = local_lipschitz_constants(near_balls, near_margins, u, distances, values, data_safe, gradient_points,
                                                          gradient_norms, model.lipschitz, p_.local_neighbours,
                                                          p_.local_reach, p_.local_floor);
    LocalLipschitz& local = model.local_constants;
    local.constants = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(model.balls.size()), m());
    local.reach = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model.balls.size()));
    for (std::size_t b = 0; b < near_index.size(); ++b) {
      local.constants.row(near_index[b]) = near.constants.row(static_cast<Eigen::Index>(b));
      local.reach[near_index[b]] = near.reach[static_cast<Eigen::Index>(b)];
    }
    model.local = true;
    // The ball a safe point certifies alone: its local radius, within its
    // reach (none while no constraint has shown a slope: then the balls keep
    // initial_radius, nothing being known).
    for (std::size_t b = 0; b < model.balls.size() && any_slope; ++b) {
      const auto bi = static_cast<Eigen::Index>(b);
      if (!(local.reach[bi] > 0.0)) continue;
      double r = std::min(cap, local.reach[bi]);
      for (int j = 0; j < m(); ++j)
        if (model.lipschitz[j] > 0.0) r = std::min(r, model.margins(bi, j) / local.constants(bi, j));
      if (r > model.balls[b].radius) {
        sum += r - model.balls[b].radius;
        model.balls[b].radius = r;
      }
    }
  }
  model.mean_radius = sum / static_cast<double>(model.balls.size());
  model.certificate =
      std::make_shared<const DirectionalCertificate>(model.balls, model.margins, model.lipschitz, model.directions);
  return model;
}

Eigen::VectorXd SafeSearch::screen(const SafetyModel& model, const Eigen::VectorXd& x, bool& projected) const {
  const Eigen::VectorXd u = model.t_inv * (x - model.center);
  const Eigen::VectorXd v = project_into_balls(u, model.balls);
  projected = v != u;
  if (!projected) return x;
  return from_u(model, v);  // a convex combination of two points of the box, up to round-off
}

void SafeSearch::propose_around(const Eigen::VectorXd& center, const Eigen::MatrixXd& t,
                                const Eigen::MatrixXd& model_t, int count, int select) {
  std::vector<Eigen::VectorXd> raw, probes;
  const Eigen::MatrixXd t_inv = model_t.inverse();
  const int draws = count * std::max(1, select);
  for (int k = 0; k < draws; ++k) {
    raw.push_back(mirrored_into_box(center + t * draw(k), settings_.bounds));
    probes.push_back(t_inv * (raw.back() - center));
  }
  const SafetyModel model = safety_model(center, model_t, probes);
  last_lipschitz_ = model.lipschitz.size() ? model.lipschitz.maxCoeff() : 0.0;
  last_radius_ = model.mean_radius;
  last_projected_ = 0;
  std::vector<Eigen::VectorXd> screened;
  std::vector<int> moved;
  for (const auto& x : raw) {
    bool projected = false;
    screened.push_back(screen(model, x, projected));
    moved.push_back(projected ? 1 : 0);
  }
  chosen_.clear();
  if (draws == count) {
    for (int k = 0; k < count; ++k) chosen_.push_back(k);
  } else {
    // The objective's GP over the window's safe points (u-coordinates of the
    // model), its mean at every screened draw; the `count` lowest are kept.
    std::vector<Eigen::VectorXd> us;
    std::vector<double> fs;
    for (std::size_t k = archive_.size(); k-- > 0 && static_cast<long>(us.size()) < p_.window;) {
      const Point& p = archive_[k];
      if (!p.safe || !p.e.objective_evaluated || !std::isfinite(p.e.f)) continue;
      us.push_back(t_inv * (p.x - center));
      fs.push_back(p.e.f);
    }
    std::vector<double> score(raw.size(), 0.0);
    if (us.size() >= 2) {
      Eigen::MatrixXd u(static_cast<Eigen::Index>(us.size()), n());
      Eigen::VectorXd y(static_cast<Eigen::Index>(us.size()));
      for (std::size_t i = 0; i < us.size(); ++i) {
        u.row(static_cast<Eigen::Index>(i)) = us[i].transpose();
        y[static_cast<Eigen::Index>(i)] = fs[i];
      }
      GaussianProcess best, candidate;
      double best_ll = -std::numeric_limits<double>::infinity();
      for (const double scale : gp_length_scales(pairwise_distances(u), std::sqrt(static_cast<double>(n())))) {
        try {
          candidate.fit_max_likelihood(std::make_shared<const GpCorrelation>(u, scale, 1e-8), y);
        } catch (const std::invalid_argument&) {
          continue;
        }
        if (candidate.log_marginal_likelihood() > best_ll) {
          best_ll = candidate.log_marginal_likelihood();
          best = candidate;
        }
      }
      if (std::isfinite(best_ll))
        for (std::size_t k = 0; k < raw.size(); ++k) score[k] = best.mean(t_inv * (screened[k] - center));
    }
    std::vector<int> order(raw.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return score[static_cast<std::size_t>(a)] < score[static_cast<std::size_t>(b)]; });
    for (int k = 0; k < count; ++k) chosen_.push_back(order[static_cast<std::size_t>(k)]);
  }
  for (const int k : chosen_) {
    candidates_.push_back(screened[static_cast<std::size_t>(k)]);
    last_projected_ += moved[static_cast<std::size_t>(k)];
  }
}

// ---- safe-cmaes ----------------------------------------------------------

class SafeCmaes final : public SafeSearch {
 public:
  explicit SafeCmaes(const OptimizerSettings& settings) : SafeSearch(settings, kSafeCmaes, false) {
    const int nn = n(), lambda = p_.lambda;
    mu_ = lambda / 2;
    weights_.resize(mu_);
    for (int i = 0; i < mu_; ++i) weights_[i] = std::log((lambda + 1) / 2.0) - std::log(i + 1.0);
    weights_ /= weights_.sum();
    mu_eff_ = 1.0 / weights_.squaredNorm();
    const double nd = nn;
    c_sigma_ = (mu_eff_ + 2.0) / (nd + mu_eff_ + 5.0);
    d_sigma_ = 1.0 + 2.0 * std::max(0.0, std::sqrt((mu_eff_ - 1.0) / (nd + 1.0)) - 1.0) + c_sigma_;
    c_c_ = (4.0 + mu_eff_ / nd) / (nd + 4.0 + 2.0 * mu_eff_ / nd);
    c_1_ = 2.0 / ((nd + 1.3) * (nd + 1.3) + mu_eff_);
    c_mu_ = std::min(1.0 - c_1_, 2.0 * (mu_eff_ - 2.0 + 1.0 / mu_eff_) / ((nd + 2.0) * (nd + 2.0) + mu_eff_));
    chi_n_ = std::sqrt(nd) * (1.0 - 1.0 / (4.0 * nd) + 1.0 / (21.0 * nd * nd));
    sigma_ = p_.sigma0;
    c_ = Eigen::MatrixXd::Identity(nn, nn);
    mean_ = settings.x0;
    p_sigma_ = p_c_ = Eigen::VectorXd::Zero(nn);
  }

  Eigen::VectorXd mean() const override { return mean_; }

 private:
  void eigen(Eigen::MatrixXd& b, Eigen::VectorXd& d) const {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(c_);
    b = eig.eigenvectors();
    d = eig.eigenvalues().cwiseMax(1e-300).cwiseSqrt();
  }
  Eigen::MatrixXd transform(const Eigen::MatrixXd& b, const Eigen::VectorXd& d) const {
    return sigma_ * scale_.asDiagonal() * b * d.asDiagonal();
  }

  void start() override { mean_ = best_safe().x; }

  void propose(int count) override {
    Eigen::MatrixXd b;
    Eigen::VectorXd d;
    eigen(b, d);
    const Eigen::MatrixXd t = transform(b, d);
    propose_around(mean_, t, t, count);
  }

  void update(std::size_t first) override {
    Eigen::MatrixXd b;
    Eigen::VectorXd d;
    eigen(b, d);
    const Eigen::MatrixXd t_inv = transform(b, d).inverse();
    const int lambda = static_cast<int>(archive_.size() - first);
    std::vector<int> order(static_cast<std::size_t>(lambda));
    std::iota(order.begin(), order.end(), 0);
    auto value = [&](int k) -> const Point& { return archive_[first + static_cast<std::size_t>(k)]; };
    std::stable_sort(order.begin(), order.end(), [&](int a, int c) {
      const Point& pa = value(a);
      const Point& pc = value(c);
      const bool fa = pa.safe && pa.e.objective_evaluated && std::isfinite(pa.e.f);
      const bool fc = pc.safe && pc.e.objective_evaluated && std::isfinite(pc.e.f);
      if (fa != fc) return fa;
      return fa ? pa.e.f < pc.e.f : pa.e.violation() < pc.e.violation();
    });
    // The projected samples, as steps z in the distribution's coordinates.
    const int mu = std::min(mu_, lambda);
    Eigen::VectorXd w = weights_.head(mu);
    w /= w.sum();
    const double mu_eff = 1.0 / w.squaredNorm();
    Eigen::VectorXd z_w = Eigen::VectorXd::Zero(n()), y_w = Eigen::VectorXd::Zero(n());
    Eigen::MatrixXd rank_mu = Eigen::MatrixXd::Zero(n(), n());
    for (int i = 0; i < mu; ++i) {
      const Eigen::VectorXd z = t_inv * (value(order[static_cast<std::size_t>(i)]).x - mean_);
      const Eigen::VectorXd y = b * d.asDiagonal() * z;
      z_w += w[i] * z;
      y_w += w[i] * y;
      rank_mu += w[i] * y * y.transpose();
    }
    mean_ += sigma_ * scale_.cwiseProduct(y_w);
    p_sigma_ = (1.0 - c_sigma_) * p_sigma_ + std::sqrt(c_sigma_ * (2.0 - c_sigma_) * mu_eff) * (b * z_w);
    const double gen = static_cast<double>(generation_ + 1);
    const bool h_sigma = p_sigma_.norm() / std::sqrt(1.0 - std::pow(1.0 - c_sigma_, 2.0 * gen)) <
                         (1.4 + 2.0 / (n() + 1.0)) * chi_n_;
    p_c_ = (1.0 - c_c_) * p_c_ + (h_sigma ? std::sqrt(c_c_ * (2.0 - c_c_) * mu_eff) : 0.0) * y_w;
    const double delta = h_sigma ? 0.0 : c_c_ * (2.0 - c_c_);
    c_ = (1.0 - c_1_ - c_mu_ + c_1_ * delta) * c_ + c_1_ * p_c_ * p_c_.transpose() + c_mu_ * rank_mu;
    c_ = 0.5 * (c_ + c_.transpose()).eval();
    sigma_ *= std::exp((c_sigma_ / d_sigma_) * (p_sigma_.norm() / chi_n_ - 1.0));
    mean_ = mean_.cwiseMax(settings_.bounds.lower).cwiseMin(settings_.bounds.upper);
    ++generation_;
  }

  json own_state() const override {
    return {{"mean", detail::vector_to_json(mean_)},
            {"p_sigma", detail::vector_to_json(p_sigma_)},
            {"p_c", detail::vector_to_json(p_c_)}};
  }
  void set_own_state(const json& s) override {
    mean_ = detail::vector_from_json(s.at("mean"));
    p_sigma_ = detail::vector_from_json(s.at("p_sigma"));
    p_c_ = detail::vector_from_json(s.at("p_c"));
    if (mean_.size() != n() || p_sigma_.size() != n() || p_c_.size() != n())
      throw std::invalid_argument(name_ + " set_state: 'own' does not match the dimension");
  }

  int mu_ = 0;
  Eigen::VectorXd weights_;
  double mu_eff_ = 0, c_sigma_ = 0, d_sigma_ = 0, c_c_ = 0, c_1_ = 0, c_mu_ = 0, chi_n_ = 0;
  Eigen::VectorXd mean_, p_sigma_, p_c_;
};

// ---- safe-trust ----------------------------------------------------------

class SafeTrust final : public SafeSearch {
 public:
  explicit SafeTrust(const OptimizerSettings& settings) : SafeSearch(settings, kSafeTrust, true) {
    const double nd = n(), lambda = p_.lambda;
    // (1+λ)-CMA-ES (Igel, Suttorp, Hansen, GECCO 2006) defaults.
    p_target_ = 1.0 / (5.0 + std::sqrt(lambda) / 2.0);
    c_p_ = p_target_ * lambda / (2.0 + p_target_ * lambda);
    d_ = 1.0 + nd / (2.0 * lambda);
    c_c_ = 2.0 / (nd + 2.0);
    c_cov_ = 2.0 / (nd * nd + 6.0);
    sigma_ = p_.sigma0;
    c_ = Eigen::MatrixXd::Identity(n(), n());
    p_c_ = Eigen::VectorXd::Zero(n());
    p_succ_ = p_target_;
    trust_ = p_.initial_radius;
  }

  Eigen::VectorXd mean() const override { return best_safe_or_start(); }
  std::vector<std::pair<std::string, double>> diagnostics() const override {
    auto d = SafeSearch::diagnostics();
    d.emplace_back("trust_radius", trust_);
    return d;
  }

 private:
  Eigen::VectorXd best_safe_or_start() const { return archive_.empty() ? settings_.x0 : best_safe().x; }
  bool empirical_slopes() const override { return true; }
  bool maximum_likelihood_gp() const override { return true; }
  bool data_length_scales() const override { return true; }
  double radius_cap() const override { return std::min(trust_, p_.max_radius); }
  bool directional_certificate() const override { return p_.directional; }
  bool local_certificate() const override { return p_.local_lipschitz; }

  bool withdraws_gp_bounds() const override { return p_.gp_withdraw; }

  /// SafeOpt's test: every constraint's upper confidence bound μ + β s <= 0
  /// (one without a GP, constant so far, by its value at the best point).
  /// With gp_withdraw, constraint by constraint: the Lipschitz bound of j
  /// (isotropic, `lipschitz_covers`) or, unless one of the last `window`
  /// evaluations violated j, its upper confidence bound.
  bool ucb_safe(const SafetyModel& model, const Eigen::VectorXd& u) const {
    const Point& best = best_safe();
    std::vector<Eigen::VectorXd> r(model.correlations.size());
    std::vector<double> explained(model.correlations.size(), -1.0);
    Eigen::VectorXd distance;
    if (p_.gp_withdraw) {
      distance.resize(static_cast<Eigen::Index>(model.balls.size()));
      for (std::size_t b = 0; b < model.balls.size(); ++b) distance[static_cast<Eigen::Index>(b)] = (u - model.balls[b].center).norm();
    }
    for (int j = 0; j < m(); ++j) {
      if (p_.gp_withdraw) {
        const double l = model.lipschitz[j];
        if (l > 0.0 && lipschitz_covers(distance, model.margins, j, l)) continue;
        if (model.gp_withdrawn[static_cast<std::size_t>(j)]) return false;
      }
      const int k = model.gp_of[static_cast<std::size_t>(j)];
      if (k < 0) {
        if (!(best.e.g[static_cast<std::size_t>(j)] <= 0.0)) return false;
        continue;
      }
      const GaussianProcess& gp = model.gps[static_cast<std::size_t>(k)];
      const auto c = static_cast<std::size_t>(model.gp_correlation[static_cast<std::size_t>(k)]);
      if (explained[c] < 0.0) {
        r[c] = model.correlations[c]->column(u);
        explained[c] = model.correlations[c]->explained(r[c]);
      }
      const double spread = model.gp_inflation[static_cast<std::size_t>(k)] * std::sqrt(gp.variance_of(explained[c]));
      if (!(gp.mean_of(r[c]) + p_.ucb_beta * spread <= 0.0)) return false;
    }
    return true;
  }

  // The trust region (distance <= trust_ from the nearest safe point, in
  // u-units), inside it the point itself when a Lipschitz ball certifies it,
  // else the farthest point of the segment from its ball projection towards
  // it up to which every check is certified, constraint by constraint by the
  // Lipschitz bounds or (gp_bound) by the GP's upper confidence bound
  // (checked at kSegmentChecks equally spaced points, the last interval
  // refined by bisection): the certified region grows connected from the
  // balls and never jumps over a point that is not certified.
  Eigen::VectorXd screen(const SafetyModel& model, const Eigen::VectorXd& x, bool& projected) const override {
    Eigen::VectorXd u = model.t_inv * (x - model.center);
    std::vector<SafeBall> trust_balls = model.balls;
    for (auto& b : trust_balls) b.radius = std::min(trust_, p_.max_radius);
    const Eigen::VectorXd in_trust = project_into_balls(u, trust_balls);
    projected = in_trust != u;
    u = in_trust;
    const Eigen::VectorXd certain = project_into_balls(u, model.balls);
    if (certain == u) return projected ? from_u(model, u) : x;
    // A point the bounds certify needs no path: each bound holds from its
    // own safe centre (the GP bound, which does not, is read along the segment).
    if (p_.directional && model.certificate->certified(u)) return projected ? from_u(model, u) : x;
    auto accepted = [&](const Eigen::VectorXd& v) {
      return model.certified(v) || (p_.gp_bound && ucb_safe(model, v));
    };
    constexpr int kSegmentChecks = 8, kBisections = 5;
    double lo = 0.0, hi = 1.0;  // certain + t (u − certain): [0, lo] certified
    bool whole = true;
    for (int k = 1; k <= kSegmentChecks; ++k) {
      const double t = static_cast<double>(k) / kSegmentChecks;
      if (!accepted(certain + t * (u - certain))) {
        hi = t;
        whole = false;
        break;
      }
      lo = t;
    }
    if (whole) return projected ? from_u(model, u) : x;
    projected = true;
    for (int step = 0; step < kBisections; ++step) {
      const double mid = 0.5 * (lo + hi);
      if (accepted(certain + mid * (u - certain))) lo = mid;
      else hi = mid;
    }
    return from_u(model, certain + lo * (u - certain));
  }

  void start() override {}

  // The samples are drawn with T = σ S A (S = diag(initial_step), A Aᵀ = C);
  // the safety model lives in the coordinates of the shape alone,
  // M = S A / det(A)^{1/n}: σ, which the success rule drives up while the
  // screen shortens the steps, must not rescale the balls, the trust radius
  // or the GPs' length scales.
  void propose(int count) override {
    const Eigen::MatrixXd a = c_.llt().matrixL();
    const double volume = std::exp(a.diagonal().array().log().sum() / n());
    propose_around(best_safe().x, sigma_ * scale_.asDiagonal() * a, scale_.asDiagonal() * a / volume, count, p_.select);
  }

  void update(std::size_t first) override {
    // The parent of this generation: the best safe point before it.
    const Point* parent = nullptr;
    for (std::size_t i = 0; i < first; ++i) {
      const Point& p = archive_[i];
      if (p.safe && p.e.objective_evaluated && std::isfinite(p.e.f) && (!parent || p.e.f < parent->e.f)) parent = &p;
    }
    // The success rule and the covariance update read only the children the
    // screen kept as drawn (x = mirror(parent + σ S A z_k), recomputed from
    // the draw): a child the screen moved was not drawn from the distribution,
    // and its step, cut to the safe region, says nothing of σ.
    const Eigen::MatrixXd t_draw = sigma_ * scale_.asDiagonal() * Eigen::MatrixXd(c_.llt().matrixL());
    const Point* child = nullptr;
    for (std::size_t i = first; i < archive_.size(); ++i) {
      const Point& p = archive_[i];
      const std::size_t k = i - first;
      const int drawn = k < chosen_.size() ? chosen_[k] : static_cast<int>(k);
      if (mirrored_into_box(parent->x + t_draw * draw(drawn), settings_.bounds) != p.x) continue;
      if (p.safe && p.e.objective_evaluated && std::isfinite(p.e.f) && p.e.f < parent->e.f &&
          (!child || p.e.f < child->e.f))
        child = &p;
    }
    const bool success = child != nullptr;
    p_succ_ = (1.0 - c_p_) * p_succ_ + c_p_ * (success ? 1.0 : 0.0);
    if (success) {
      const Eigen::VectorXd y = (child->x - parent->x).cwiseQuotient(scale_) / sigma_;
      if (p_succ_ < 0.44) {
        p_c_ = (1.0 - c_c_) * p_c_ + std::sqrt(c_c_ * (2.0 - c_c_)) * y;
        c_ = (1.0 - c_cov_) * c_ + c_cov_ * p_c_ * p_c_.transpose();
      } else {
        p_c_ = (1.0 - c_c_) * p_c_;
        c_ = (1.0 - c_cov_) * c_ + c_cov_ * (p_c_ * p_c_.transpose() + c_c_ * (2.0 - c_c_) * c_);
      }
      c_ = 0.5 * (c_ + c_.transpose()).eval();
    }
    sigma_ *= std::exp((p_succ_ - p_target_) / (d_ * (1.0 - p_target_)));
    // A sample's length is about σ √n in the model's units; beyond twice the
    // largest trust radius every sample would be cut back, so σ stops there.
    sigma_ = std::min(sigma_, 2.0 * p_.max_radius / std::sqrt(static_cast<double>(n())));
    trust_ = last_unsafe_ > 0 ? std::max(1e-6, trust_ * p_.trust_shrink) : std::min(p_.max_radius, trust_ * p_.trust_growth);
    ++generation_;
  }

  json own_state() const override {
    using detail::double_to_json;
    return {{"p_c", detail::vector_to_json(p_c_)},
            {"p_succ", double_to_json(p_succ_)},
            {"trust", double_to_json(trust_)},
            {"chosen", chosen_}};
  }
  void set_own_state(const json& s) override {
    p_c_ = detail::vector_from_json(s.at("p_c"));
    if (p_c_.size() != n()) throw std::invalid_argument(name_ + " set_state: 'p_c' does not match the dimension");
    p_succ_ = detail::double_from_json(s.at("p_succ"));
    trust_ = detail::double_from_json(s.at("trust"));
    chosen_.clear();
    if (const auto it = s.find("chosen"); it != s.end()) {
      if (!it->is_array()) throw std::invalid_argument(name_ + " set_state: 'chosen' must be a list of draw indices");
      for (const auto& k : *it) {
        if (!k.is_number_integer() || k.get<long>() < 0 || k.get<long>() >= static_cast<long>(p_.lambda) * p_.select)
          throw std::invalid_argument(name_ + " set_state: 'chosen' holds a draw index out of range");
        chosen_.push_back(k.get<int>());
      }
    }
  }

  double p_target_ = 0, c_p_ = 0, d_ = 0, c_c_ = 0, c_cov_ = 0;
  Eigen::VectorXd p_c_;
  double p_succ_ = 0, trust_ = 0;
};

}  // namespace

std::unique_ptr<Optimizer> detail::make_safe_cmaes_optimizer(const OptimizerSettings& settings) {
  return std::make_unique<SafeCmaes>(settings);
}

std::unique_ptr<Optimizer> detail::make_safe_trust_optimizer(const OptimizerSettings& settings) {
  return std::make_unique<SafeTrust>(settings);
}

}  // namespace safeprio::optimize
