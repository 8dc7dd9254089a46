// One episode of a scenario: priority parameters → simulate T at dt with the
// soft-priority controller → fitness φ (maximized) and one value per
// constraint (g ≤ 0 feasible), optionally with the time series.
//
// Sampling: control step k (k = 0 … N−1, N = T/dt) reads the state x_k,
// computes u_k and advances Bullet. Constraints look at (x_k, u_k) for
// k ≡ 0 (mod constraints.sample_stride), the fitness sums over
// k ≡ 0 (mod fitness.stride) — every 10th sample in the authors' setting.
//
// Failure is data, never an exception: a rollout whose state becomes
// non-finite, whose |q̇| exceeds episode.divergence_velocity, or whose M is
// not positive definite ends with status "diverged …", every constraint set
// to kDivergedViolation and the worst fitness the (clipped) terms allow.
#pragma once

#include "safeprio/control/multi_task_controller.hpp"
#include "safeprio/control/priority_profile.hpp"
#include "safeprio/engine/rollout/perturbation.hpp"
#include "safeprio/engine/scenario/scenario_model.hpp"
#include "safeprio/engine/sim/sim_world.hpp"

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace safeprio::engine {

/// The value every constraint gets when a rollout diverges.
inline constexpr double kDivergedViolation = 1e6;

/// Time series of one rollout: named columns, one row per recorded step.
struct TimeSeries {
  std::vector<std::string> columns;
  std::vector<double> values;  ///< row-major, rows() × columns.size()
  std::size_t rows() const { return columns.empty() ? 0 : values.size() / columns.size(); }
  double at(std::size_t row, std::size_t column) const { return values[row * columns.size() + column]; }
  /// Index of a column; throws std::out_of_range when absent.
  std::size_t column(const std::string& name) const;
  /// CSV with a header line, full double precision.
  std::string csv() const;
  /// Replaces `path` with csv() atomically; throws optimize::WriteError.
  void write_csv(const std::string& path) const;
};

struct RolloutOptions {
  /// Return as soon as a sampled constraint is violated (the values left are
  /// lower bounds, the violated ones > 0; the fitness is not computed).
  bool stop_at_first_violation = false;
  /// Record the time series every `record_stride` control steps (0: off).
  int record_stride = 0;
  /// Skip the exact distance of a link (or self) pair whose bounding-sphere
  /// bound proves it cannot change the aggregated constraint value
  /// (docs/GEOMETRY.md); the constraint values are bitwise the same either way.
  bool cull_geometry = true;
  /// Called with the world at every state the rollout visits (the start,
  /// then after every control step) for the audit; null: none.
  std::function<void(SimWorld&)>* on_state = nullptr;
  /// Aggregate every constraint by its max over the samples (a signed margin),
  /// whatever constraints.aggregation says (EvaluationMode::kMargins).
  bool margins = false;
};

struct RolloutResult {
  double fitness = std::numeric_limits<double>::quiet_NaN();  ///< φ, NaN when not computed
  bool fitness_computed = false;
  std::vector<double> constraints;  ///< one per ScenarioModel::constraint_names()
  std::string status;               ///< "" | "diverged at t = … s: …" | "stopped at first violation at t = … s"
  bool diverged = false;
  int steps = 0;                    ///< control steps simulated
  TimeSeries series;                ///< filled when recording

  int violated_count() const;
  bool feasible() const { return violated_count() == 0; }
};

/// A worker: its own SimWorld, controller and buffers for one ScenarioModel.
/// Not thread-safe; use one per thread. run() allocates nothing per step
/// unless recording.
///
/// Balance constraints (constraints.balance) pair the state x_k of sample k
/// (CoM, soles, base height) with the feet's wrenches of the step from x_k
/// (the ground's answer to u_k): such a sample is completed, and checked
/// for stop_at_first_violation, after the step.
class Rollout {
 public:
  explicit Rollout(const ScenarioModel& model);
  /// A worker for one perturbed robot and task (perturbation.hpp): Bullet
  /// simulates the perturbed plant while the controller keeps the nominal
  /// model; start, targets and obstacles are offset; applied torques get
  /// the noise and delay. Fitness and constraints are those of this world
  /// (the perturbed targets, the commanded torques, the moved obstacles).
  Rollout(const ScenarioModel& model, const Perturbation& perturbation);
  ~Rollout();
  Rollout(const Rollout&) = delete;
  Rollout& operator=(const Rollout&) = delete;

  /// Throws std::invalid_argument for a parameter vector of the wrong size
  /// or with non-finite values.
  RolloutResult run(const Eigen::VectorXd& params, const RolloutOptions& options = {});

  /// Simulates with fixed priorities α (dim task count) instead of the
  /// profile: for tests and diagnostics.
  RolloutResult run_fixed_alpha(const Eigen::VectorXd& alpha, const RolloutOptions& options = {});

  const ScenarioModel& model() const { return model_; }
  SimWorld& world() { return *world_; }
  control::MultiTaskController& controller() { return *controller_; }

 private:
  RolloutResult simulate(const Eigen::VectorXd* fixed_alpha, const RolloutOptions& options);
  /// The values of one sample into sample_ (the balance part: its state at
  /// x_k; the feet's wrenches come with finish_balance after the step).
  void sample_constraints(const Eigen::VectorXd& u, const std::vector<double>& g, bool cull);
  /// The balance part of a sample's state x_k (CoM, soles, base height).
  void start_balance();
  /// The balance values of the sample: the state of start_balance and
  /// the wrenches of the step just taken.
  void finish_balance();
  /// The balance values of sample_ into the g_ columns of the series' last row.
  void record_balance(TimeSeries& series) const;
  /// Adds sample_ to the aggregate g; true when a value is violated (or NaN).
  bool aggregate(bool integral, std::vector<double>& g) const;
  double finish_fitness(bool diverged) const;
  /// The series' columns, and room for every row of a rollout recorded every `stride` steps.
  void start_series(TimeSeries& series, int stride);
  /// Appends the row of step k; allocates nothing (start_series reserved it).
  void record(TimeSeries& series, const Eigen::VectorXd& u, int k);
  /// The series has push_fx, push_fy, push_fz: a floating base, or a
  /// fixed one with disturbances (a fixed base's series is otherwise unchanged).
  bool push_columns() const { return world_->floating_base() || !pushes_.empty(); }
  /// A floating base: the index of the first foot without a contact point, or −1.
  int lost_foot() const;

  const ScenarioModel& model_;
  std::unique_ptr<RobotModel> plant_;  ///< the perturbed robot Bullet simulates (null: the nominal one)
  std::unique_ptr<SimWorld> world_;
  Eigen::VectorXd q0_;                 ///< start state of this worker's rollouts
  BaseState start_base_;               ///< a floating base's start (seated on the ground)
  double torque_noise_Nm_ = 0.0;
  std::uint64_t noise_seed_ = 0;
  bool delay_ = false;
  Eigen::VectorXd applied_, previous_u_;  ///< torques to the plant (noise, delay)
  std::unique_ptr<control::MultiTaskController> controller_;
  std::unique_ptr<control::PriorityProfile> profile_;
  control::DynamicsView view_;
  control::ViewRequest view_request_;  ///< what the controller needs of the view
  Eigen::VectorXd alpha_, u_, error_;
  Eigen::MatrixXd distances_;          ///< (check points, then links) × obstacles
  Eigen::MatrixXd skip_from_;          ///< links × obstacles: culling thresholds
  Eigen::VectorXd self_, self_skip_from_;
  /// Recording's scratch, sized once: the task errors, every check-point,
  /// link and self distance, and the series' first balance column.
  Eigen::VectorXd record_error_, record_self_;
  Eigen::MatrixXd record_distances_;
  std::size_t balance_column_ = 0;
  std::vector<std::vector<int>> tracking_tasks_;  ///< per fitness term: task indices (empty: effort)
  std::vector<double> term_sums_;
  std::vector<double> sample_;          ///< constraint values at one sample
  struct Push {                         ///< a disturbance resolved on the model
    BodyPoint point;                    ///< where it acts (body −1: the base)
    Eigen::Vector3d force_N;
    int first_step = 0, end_step = 0;   ///< acts during the steps k ∈ [first, end)
  };
  std::vector<Push> pushes_;
  std::vector<FootSample> feet_;        ///< the balance constraints' feet at one sample
  BalanceSample balance_;               ///< their state (feet_ the feet)
};

}  // namespace safeprio::engine
