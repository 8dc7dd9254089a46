#include "safeprio/engine/rollout/rollout.hpp"

#include "safeprio/optimize/file_output.hpp"
#include "safeprio/optimize/random.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace safeprio::engine {
namespace {

std::string time_text(double t_s) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << t_s;
  return out.str();
}

}  // namespace

std::size_t TimeSeries::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return i;
  throw std::out_of_range("time series has no column '" + name + "'");
}

std::string TimeSeries::csv() const {
  std::ostringstream out;
  for (std::size_t c = 0; c < columns.size(); ++c) out << (c ? "," : "") << columns[c];
  out << '\n' << std::setprecision(17);
  for (std::size_t r = 0; r < rows(); ++r) {
    for (std::size_t c = 0; c < columns.size(); ++c) out << (c ? "," : "") << at(r, c);
    out << '\n';
  }
  return out.str();
}

void TimeSeries::write_csv(const std::string& path) const { optimize::write_file_atomic(path, csv()); }

int RolloutResult::violated_count() const {
  int count = 0;
  for (double g : constraints) count += (std::isnan(g) || g > 0.0) ? 1 : 0;
  return count;
}

Rollout::Rollout(const ScenarioModel& model) : Rollout(model, Perturbation{}) {}

Rollout::Rollout(const ScenarioModel& model, const Perturbation& perturbation) : model_(model) {
  const Scenario& s = model.scenario();
  const bool floating = s.robot.base_type == BaseType::kFloating;
  // The scenario reader refuses a robustness section with a floating base;
  // this guards the Perturbation a caller builds itself.
  if (floating && !perturbation.nominal())
    throw ScenarioError(s.error_prefix("robustness") +
                        "a floating base runs the nominal robot only for now (no perturbed rollouts)");
  WorldOptions world_options;
  world_options.dt_s = s.episode.dt_s;
  world_options.joint_damping_Nms = perturbation.joint_damping_Nms;
  world_options.joint_friction_Nm = perturbation.joint_friction_Nm;
  world_options.friction_velocity_radps = perturbation.friction_velocity_radps;
  world_options.floating_base = floating;
  if (perturbation.changes_plant()) {
    plant_ = std::make_unique<RobotModel>(perturbed_plant(model.robot(), perturbation));
    world_ = std::make_unique<SimWorld>(model.robot(), *plant_, world_options);
  } else {
    world_ = std::make_unique<SimWorld>(model.robot(), world_options);
  }
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    Obstacle obstacle = s.obstacles[i];
    if (!perturbation.obstacle_offset_m.empty()) {
      const Eigen::Vector3d& offset = perturbation.obstacle_offset_m[i];
      if (obstacle.type == ObstacleType::kPlane) obstacle.offset_m += offset(0);
      else obstacle.pose.translation_m += offset;
    }
    world_->add_obstacle(obstacle);
  }
  q0_ = s.q0;
  if (perturbation.q0_offset_rad.size() != 0) q0_ += perturbation.q0_offset_rad;
  if (floating) {
    // The ground, the soles, and the start: the scenario's base pose with its
    // height set so that the soles stand on the ground (SimWorld::seat_on_ground).
    world_->add_ground(s.contacts.friction, s.contacts.ground_height_m);
    for (const FootSpec& foot : s.contacts.feet) world_->add_foot(foot.frame, 0.5 * foot.size_m);
    start_base_ = world_->seat_on_ground(model.robot().base_pose(), q0_);
    feet_.resize(static_cast<std::size_t>(world_->n_feet()));
    balance_.feet = feet_.data();
    const BalanceSpec& b = s.constraints.balance;
    balance_.min_base_height_m =
        b.min_base_height_m ? *b.min_base_height_m
                            : 0.5 * (start_base_.pose.translation_m.z() - s.contacts.ground_height_m);
  }
  // Disturbances: the step from x_k pushes when t_k = k dt ∈ [start, start + duration).
  for (const DisturbanceSpec& d : s.disturbances) {
    const LinkFrame& link = model.robot().links()[static_cast<std::size_t>(model.robot().link_index(d.link))];
    const auto step_at = [&](double t_s) { return static_cast<int>(std::ceil(t_s / s.episode.dt_s - 1e-9)); };
    pushes_.push_back({BodyPoint{link.body, link.in_body.apply(d.point_m)}, d.force_N, step_at(d.start_s),
                       step_at(d.start_s + d.duration_s)});
  }
  torque_noise_Nm_ = perturbation.torque_noise_Nm;
  noise_seed_ = perturbation.noise_seed;
  delay_ = perturbation.delay;
  for (const auto& name : s.constraints.check_points) world_->add_check_point(name);
  for (const int body : model.link_bodies()) world_->add_link_check(body);
  for (const auto& [a, b] : model.self_pairs()) world_->add_self_pair(a, b);

  const int dof = model.dof();
  std::vector<std::unique_ptr<control::Task>> tasks;
  std::vector<control::TaskTorqueSettings> settings;
  for (std::size_t i = 0; i < s.tasks.size(); ++i) {
    const TaskSpec& t = s.tasks[i];
    if (t.type == TaskType::kCartesianPosition) {
      const int frame = world_->request_frame(t.frame);
      Eigen::VectorXd target = t.target;
      if (!perturbation.target_offset_m.empty()) target += perturbation.target_offset_m[i];
      tasks.push_back(std::make_unique<control::CartesianPositionTask>(t.name, frame, target, t.kp, t.kd));
    } else if (t.type == TaskType::kCartesianOrientation) {
      const int index = world_->request_orientation(model.link_of(t.frame));
      tasks.push_back(std::make_unique<control::CartesianOrientationTask>(
          t.name, index, rotation_from_rpy(t.target.head<3>()), t.kp, t.kd));
    } else if (t.type == TaskType::kCenterOfMass) {
      world_->request_center_of_mass();
      tasks.push_back(std::make_unique<control::CenterOfMassTask>(t.name, t.target, t.kp, t.kd));
    } else {
      tasks.push_back(std::make_unique<control::PostureTask>(t.name, t.target, t.kp, t.kd));
    }
    settings.push_back(t.torque);
  }
  controller_ = std::make_unique<control::MultiTaskController>(dof, std::move(tasks), std::move(settings),
                                                               floating ? 6 * world_->n_feet() : -1);
  profile_ = std::make_unique<control::PriorityProfile>(static_cast<int>(s.tasks.size()), s.priorities.rbf_per_task,
                                                        s.episode.duration_s, s.priorities.width_s);
  profile_->set_time_grid(s.episode.steps(), s.episode.dt_s);
  view_ = world_->make_view();
  view_request_ = controller_->view_request(/*view_has_inverse_dynamics=*/true);
  alpha_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(s.tasks.size()));
  u_ = Eigen::VectorXd::Zero(dof);
  applied_ = Eigen::VectorXd::Zero(dof);
  previous_u_ = Eigen::VectorXd::Zero(dof);
  error_ = Eigen::VectorXd::Zero(dof > 3 ? dof : 3);
  distances_ = Eigen::MatrixXd::Zero(world_->n_check_points() + world_->n_link_checks(),
                                     static_cast<Eigen::Index>(s.obstacles.size()));
  skip_from_ = Eigen::MatrixXd::Zero(world_->n_link_checks(), static_cast<Eigen::Index>(s.obstacles.size()));
  self_ = Eigen::VectorXd::Zero(world_->n_self_pairs());
  self_skip_from_ = Eigen::VectorXd::Zero(world_->n_self_pairs());
  record_error_ = Eigen::VectorXd::Zero(error_.size());
  record_distances_ = Eigen::MatrixXd::Zero(distances_.rows(), distances_.cols());
  record_self_ = Eigen::VectorXd::Zero(self_.size());
  for (const auto& term : s.fitness.terms) {
    std::vector<int> indices;
    for (const auto& name : term.tasks)
      for (std::size_t i = 0; i < s.tasks.size(); ++i)
        if (s.tasks[i].name == name) indices.push_back(static_cast<int>(i));
    tracking_tasks_.push_back(std::move(indices));
  }
  term_sums_.assign(s.fitness.terms.size(), 0.0);
  sample_.assign(static_cast<std::size_t>(model.constraint_count()), 0.0);
}

Rollout::~Rollout() = default;

RolloutResult Rollout::run(const Eigen::VectorXd& params, const RolloutOptions& options) {
  profile_->set_parameters(params);  // validates size and finiteness
  return simulate(nullptr, options);
}

RolloutResult Rollout::run_fixed_alpha(const Eigen::VectorXd& alpha, const RolloutOptions& options) {
  if (alpha.size() != alpha_.size())
    throw std::invalid_argument("run_fixed_alpha: expected " + std::to_string(alpha_.size()) + " priorities");
  return simulate(&alpha, options);
}

// Culling is exact: a pair is skipped only when its bounding-sphere bound b
// (≤ the true distance d) gives a value g' = clearance − b that cannot change
// the aggregate, g' ≤ min(G, 0) for the aggregate G so far (max: max(G, g')
// = G; integral: max(0, g') = 0), and the true g ≤ g' cannot either.
void Rollout::sample_constraints(const Eigen::VectorXd& u, const std::vector<double>& g, bool cull) {
  const ConstraintLayout& layout = model_.constraints();
  const int n_points = world_->n_check_points(), n_links = world_->n_link_checks();
  if (n_points > 0 && distances_.cols() > 0) world_->check_point_distances(distances_.topRows(n_points));
  if (n_links > 0 && distances_.cols() > 0) {
    const std::size_t first = static_cast<std::size_t>(layout.first_distance() + n_points * distances_.cols());
    for (Eigen::Index l = 0; l < skip_from_.rows(); ++l)
      for (Eigen::Index o = 0; o < skip_from_.cols(); ++o)
        skip_from_(l, o) = layout.row_clearances_m()(n_points + l) -
                           std::min(g[first + static_cast<std::size_t>(l * skip_from_.cols() + o)], 0.0);
    world_->link_distances(distances_.bottomRows(n_links), cull ? &skip_from_ : nullptr);
  }
  if (self_.size() > 0) {
    const std::size_t first = static_cast<std::size_t>(layout.first_balance()) - static_cast<std::size_t>(self_.size());
    for (Eigen::Index p = 0; p < self_.size(); ++p)
      self_skip_from_(p) = layout.self_clearance_m() - std::min(g[first + static_cast<std::size_t>(p)], 0.0);
    world_->self_distances(self_, cull ? &self_skip_from_ : nullptr);
  }
  layout.evaluate(view_.q, view_.qd, u, distances_, sample_.data(), &self_);
  if (layout.has_balance()) start_balance();
}

void Rollout::start_balance() {
  for (int f = 0; f < world_->n_feet(); ++f) feet_[static_cast<std::size_t>(f)].sole = world_->foot_pose(f);
  balance_.com_m = world_->center_of_mass_m();
  balance_.base_height_m = world_->base().pose.translation_m.z() - world_->ground_height_m();
}

void Rollout::finish_balance() {
  for (int f = 0; f < world_->n_feet(); ++f) {
    const ContactWrench& w = world_->foot_wrench(f);
    FootSample& foot = feet_[static_cast<std::size_t>(f)];
    foot.normal_N = w.normal_N;
    foot.tangential_N = w.tangential_N;
    foot.cop_m = w.cop_m;
    foot.points = w.points;
  }
  model_.constraints().evaluate_balance(balance_, sample_.data());
}

bool Rollout::aggregate(bool integral, std::vector<double>& g) const {
  bool violated = false;
  for (std::size_t i = 0; i < g.size(); ++i) {
    const double value = sample_[i];
    if (!(value <= 0.0)) violated = true;  // NaN counts as violated
    g[i] = integral ? g[i] + std::max(0.0, value) : std::max(g[i], value);
  }
  return violated;
}

double Rollout::finish_fitness(bool diverged) const {
  const auto& terms = model_.scenario().fitness.terms;
  double phi = 0.0;
  for (std::size_t j = 0; j < terms.size(); ++j) {
    const double clip = std::isfinite(terms[j].clip) ? terms[j].clip : 1e30;
    const double sum = diverged ? clip : std::min(term_sums_[j], clip);
    phi -= terms[j].weight * sum / terms[j].scale;
  }
  return phi;
}

RolloutResult Rollout::simulate(const Eigen::VectorXd* fixed_alpha, const RolloutOptions& options) {
  const Scenario& s = model_.scenario();
  RolloutResult result;
  const bool integral = s.constraints.aggregation == Aggregation::kIntegral && !options.margins;
  result.constraints.assign(sample_.size(), integral ? 0.0 : -std::numeric_limits<double>::infinity());
  std::fill(term_sums_.begin(), term_sums_.end(), 0.0);
  if (options.record_stride > 0) start_series(result.series, options.record_stride);

  if (world_->floating_base()) world_->reset(start_base_, q0_, s.qd0);
  else world_->reset(q0_, s.qd0);
  if (options.on_state) (*options.on_state)(*world_);
  optimize::Rng noise(noise_seed_);  // the same noise in every run of this worker
  const bool actuation = torque_noise_Nm_ > 0.0 || delay_;
  const int steps = s.episode.steps();
  const double dt = s.episode.dt_s;
  const int c_stride = s.constraints.sample_stride;
  const bool balance = model_.constraints().has_balance();
  std::string failure;
  int k = 0;
  for (; k < steps; ++k) {
    // α(t), t = k·dt, first: the view skips the Jacobians of the frames
    // that only tasks with α_i = 0 read.
    if (fixed_alpha) alpha_ = *fixed_alpha;
    else profile_->evaluate_step(k, alpha_);
    controller_->request_frames(alpha_, view_request_);
    world_->update_view(view_, view_request_);
    const double t = k * dt;
    view_.time_s = t;
    if (!controller_->compute(view_, alpha_, u_)) {
      failure = world_->floating_base() ? "the contacts cannot hold the base" : "the inertia matrix is not positive definite";
      break;
    }
    if (!u_.allFinite()) {
      failure = "non-finite torque";
      break;
    }
    const bool sampled = k % c_stride == 0;
    auto stop_here = [&] {
      result.status = "stopped at first violation at t = " + time_text(t) + " s";
      result.steps = k + 1;
    };
    if (sampled) {
      sample_constraints(u_, result.constraints, options.cull_geometry);
      if (!balance && aggregate(integral, result.constraints) && options.stop_at_first_violation) {
        stop_here();
        return result;
      }
    }
    for (std::size_t j = 0; j < term_sums_.size(); ++j) {
      if (k % s.fitness.terms[j].stride != 0) continue;
      if (s.fitness.terms[j].type == FitnessTermType::kEffort) term_sums_[j] += u_.squaredNorm();
      for (const int task : tracking_tasks_[j]) {
        auto e = error_.head(3);
        controller_->task(task).error(view_, e);
        switch (s.fitness.terms[j].norm) {
          case ErrorNorm::kL1: term_sums_[j] += e.lpNorm<1>(); break;
          case ErrorNorm::kL2: term_sums_[j] += e.norm(); break;
          case ErrorNorm::kL2Squared: term_sums_[j] += e.squaredNorm(); break;
        }
      }
    }
    const bool recorded = options.record_stride > 0 && k % options.record_stride == 0;
    if (recorded) record(result.series, u_, k);
    // A recorded row between samples gets the balance values of its state too.
    if (recorded && balance && !sampled) start_balance();
    for (const Push& push : pushes_)
      if (k >= push.first_step && k < push.end_step)
        world_->apply_external_force(push.point.body, push.force_N, point_position(world_->kinematics(), push.point));
    if (actuation) {
      // One step late: u_{k−1} reaches the plant at step k (u_0 at steps 0 and 1).
      applied_ = delay_ && k > 0 ? previous_u_ : u_;
      previous_u_ = u_;
      if (torque_noise_Nm_ > 0.0)
        for (Eigen::Index i = 0; i < applied_.size(); ++i) applied_(i) += torque_noise_Nm_ * noise.normal();
      world_->step(applied_);
    } else {
      world_->step(u_);
    }
    if (options.on_state && world_->state_finite()) (*options.on_state)(*world_);
    if (!world_->state_finite()) {
      failure = "non-finite state";
      ++k;
      break;
    }
    if (balance && (sampled || recorded)) {
      finish_balance();  // the wrenches of the step just taken
      if (recorded) record_balance(result.series);
    }
    if (sampled && balance) {
      if (aggregate(integral, result.constraints) && options.stop_at_first_violation) {
        stop_here();
        return result;
      }
    }
    if (world_->qd().cwiseAbs().maxCoeff() > s.episode.divergence_velocity) {
      failure = "joint velocity above " + std::to_string(s.episode.divergence_velocity) + " rad/s";
      ++k;
      break;
    }
    if (world_->floating_base()) {
      // The controller holds every foot by a contact constraint: a sole
      // without a contact point is a robot that falls (or steps), outside its model.
      if (const int lost = lost_foot(); lost >= 0) {
        failure = "foot '" + s.contacts.feet[static_cast<std::size_t>(lost)].frame +
                  "' lost contact with the ground (the robot falls)";
        ++k;
        break;
      }
    }
  }
  result.steps = k;
  if (!failure.empty()) {
    result.diverged = true;
    result.status = "diverged at t = " + time_text(k * dt) + " s: " + failure;
    std::fill(result.constraints.begin(), result.constraints.end(), kDivergedViolation);
  }
  result.fitness = finish_fitness(result.diverged);
  result.fitness_computed = true;
  return result;
}

void Rollout::record_balance(TimeSeries& series) const {
  const ConstraintLayout& layout = model_.constraints();
  const std::size_t row = series.values.size() - series.columns.size();
  std::copy(sample_.begin() + layout.first_balance(), sample_.end(),
            series.values.begin() + static_cast<std::ptrdiff_t>(row + balance_column_));
}

int Rollout::lost_foot() const {
  for (int f = 0; f < world_->n_feet(); ++f)
    if (world_->foot_wrench(f).points == 0) return f;
  return -1;
}

void Rollout::start_series(TimeSeries& series, int stride) {
  const Scenario& s = model_.scenario();
  series.columns = {"t"};
  const auto joints = model_.robot().joint_names();
  for (const char* prefix : {"q_", "qd_", "u_"})
    for (const auto& j : joints) series.columns.push_back(prefix + j);
  if (world_->floating_base()) {
    for (const char* c : {"base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz", "base_qw", "base_vx", "base_vy",
                          "base_vz", "base_wx", "base_wy", "base_wz"})
      series.columns.push_back(c);
    for (const auto& foot : s.contacts.feet)
      for (const char* c : {"fn_", "ft_", "cop_x_", "cop_y_"}) series.columns.push_back(c + foot.frame);
    for (const char* c : {"com_x", "com_y", "com_z"}) series.columns.push_back(c);
    for (const auto& foot : s.contacts.feet)
      for (const char* c : {"sole_x_", "sole_y_", "sole_yaw_"}) series.columns.push_back(c + foot.frame);
    const ConstraintLayout& layout = model_.constraints();
    balance_column_ = series.columns.size();
    for (int i = layout.first_balance(); i < layout.size(); ++i)
      series.columns.push_back("g_" + layout.names()[static_cast<std::size_t>(i)]);
  }
  if (push_columns())
    for (const char* c : {"push_fx", "push_fy", "push_fz"}) series.columns.push_back(c);
  for (const auto& t : s.tasks) series.columns.push_back("alpha_" + t.name);
  for (const auto& t : s.tasks) series.columns.push_back("err_" + t.name);
  for (const auto& cp : model_.check_point_labels())
    for (const auto& o : s.obstacles) series.columns.push_back("dist_" + cp + "__" + o.name);
  for (const auto& link : model_.link_labels())
    for (const auto& o : s.obstacles) series.columns.push_back("dist_link_" + link + "__" + o.name);
  for (const auto& pair : model_.self_labels()) series.columns.push_back("dist_self_" + pair);
  for (const auto& t : s.tasks) {
    if (t.type != TaskType::kCartesianPosition) continue;
    for (const char* axis : {"_x", "_y", "_z"}) series.columns.push_back("pos_" + t.frame + axis);
  }
  // Every row the rollout can record (k = 0, stride, 2 stride, … < steps):
  // recording allocates nothing per row.
  series.values.reserve(series.columns.size() * static_cast<std::size_t>(s.episode.steps() / stride + 1));
}

void Rollout::record(TimeSeries& series, const Eigen::VectorXd& u, int k) {
  auto& v = series.values;
  v.push_back(view_.time_s);
  for (const Eigen::VectorXd* x : std::initializer_list<const Eigen::VectorXd*>{&view_.q, &view_.qd, &u})
    for (double value : *x) v.push_back(value);
  if (world_->floating_base()) {
    // The view's base state: the state x_k the controller saw, as q and q̇.
    const Eigen::Quaterniond turn(view_.base_rotation);
    for (const double x : {view_.base_position_m.x(), view_.base_position_m.y(), view_.base_position_m.z(), turn.x(),
                           turn.y(), turn.z(), turn.w()})
      v.push_back(x);
    for (const auto* x : {&view_.base_velocity_mps, &view_.base_omega_radps})
      for (double value : *x) v.push_back(value);
    // The feet's wrenches of the last step (zero before the first).
    for (int f = 0; f < world_->n_feet(); ++f) {
      const ContactWrench& w = world_->foot_wrench(f);
      for (const double x : {w.normal_N, w.tangential_N, w.cop_m.x(), w.cop_m.y()}) v.push_back(x);
    }
    // The state x_k: the centre of mass, and each sole's place and heading.
    const Eigen::Vector3d com = world_->center_of_mass_m();
    for (int a = 0; a < 3; ++a) v.push_back(com(a));
    for (int f = 0; f < world_->n_feet(); ++f) {
      const Pose sole = world_->foot_pose(f);
      for (const double x : {sole.translation_m.x(), sole.translation_m.y(),
                             std::atan2(sole.rotation(1, 0), sole.rotation(0, 0))})
        v.push_back(x);
    }
    // The balance values of this sample, written by record_balance after the
    // step (NaN when the step ends the rollout with a non-finite state).
    v.insert(v.end(), static_cast<std::size_t>(model_.constraints().balance_count()),
             std::numeric_limits<double>::quiet_NaN());
  }
  if (push_columns()) {
    // The disturbances' force on the step from x_k (world, N), summed.
    Eigen::Vector3d force = Eigen::Vector3d::Zero();
    for (const Push& push : pushes_)
      if (k >= push.first_step && k < push.end_step) force += push.force_N;
    for (int a = 0; a < 3; ++a) v.push_back(force(a));
  }
  for (double a : alpha_) v.push_back(a);
  for (int i = 0; i < controller_->task_count(); ++i) {
    auto head = record_error_.head(controller_->task(i).dimension());
    controller_->task(i).error(view_, head);
    v.push_back(head.norm());
  }
  // Every pair is measured (no culling): the series shows each distance.
  Eigen::MatrixXd& d = record_distances_;
  const int n_points = world_->n_check_points();
  if (d.cols() > 0 && n_points > 0) world_->check_point_distances(d.topRows(n_points));
  if (d.cols() > 0 && world_->n_link_checks() > 0) world_->link_distances(d.bottomRows(world_->n_link_checks()));
  for (Eigen::Index cp = 0; cp < d.rows(); ++cp)
    for (Eigen::Index o = 0; o < d.cols(); ++o) v.push_back(d(cp, o));
  if (record_self_.size() > 0) world_->self_distances(record_self_);
  for (double x : record_self_) v.push_back(x);
  const auto& tasks = model_.scenario().tasks;
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    if (tasks[i].type != TaskType::kCartesianPosition) continue;
    const auto& task = static_cast<const control::CartesianPositionTask&>(controller_->task(static_cast<int>(i)));
    for (int a = 0; a < 3; ++a) v.push_back(view_.frames[static_cast<std::size_t>(task.frame_index())].position_m(a));
  }
}

}  // namespace safeprio::engine
