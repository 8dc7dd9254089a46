#include "safeprio/engine/rollout/perturbation.hpp"

#include "safeprio/optimize/random.hpp"

namespace safeprio::engine {
namespace {

// One generator per family: the families' draws are independent of each other.
enum Family : std::uint64_t { kMass = 1, kCom, kDamping, kFriction, kStart, kTarget, kObstacle, kNoise, kDelay };

optimize::Rng family_rng(std::uint64_t stream_seed, Family family) {
  return optimize::Rng(optimize::candidate_seed(stream_seed, family, 0));
}

// U(−a, a).
double symmetric(optimize::Rng& rng, double a) { return a * (2.0 * rng.uniform() - 1.0); }

Eigen::Vector3d symmetric3(optimize::Rng& rng, double a) {
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) v(i) = symmetric(rng, a);
  return v;
}

// U(lo, hi) per joint.
Eigen::VectorXd uniform_range(optimize::Rng& rng, const Eigen::Vector2d& range, int n) {
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = range(0) + (range(1) - range(0)) * rng.uniform();
  return v;
}

}  // namespace

std::uint64_t perturbation_seed(std::uint64_t seed, PerturbationDomain domain, std::uint64_t index) {
  return optimize::mix_seed(seed, static_cast<std::uint64_t>(domain), index, 0);
}

Perturbation sample_perturbation(const Scenario& s, int dof, std::uint64_t stream_seed) {
  const RobustnessSpec& b = s.robustness;
  Perturbation p;
  if (b.mass > 0.0) {
    optimize::Rng rng = family_rng(stream_seed, kMass);
    for (int i = 0; i < dof; ++i) p.mass_scale.push_back(1.0 + symmetric(rng, b.mass));
  }
  if (b.com_m > 0.0) {
    optimize::Rng rng = family_rng(stream_seed, kCom);
    for (int i = 0; i < dof; ++i) p.com_offset_m.push_back(symmetric3(rng, b.com_m));
  }
  if (b.damping_Nms(1) > 0.0) {
    optimize::Rng rng = family_rng(stream_seed, kDamping);
    p.joint_damping_Nms = uniform_range(rng, b.damping_Nms, dof);
  }
  if (b.friction_Nm(1) > 0.0) {
    optimize::Rng rng = family_rng(stream_seed, kFriction);
    p.joint_friction_Nm = uniform_range(rng, b.friction_Nm, dof);
  }
  p.friction_velocity_radps = b.friction_velocity_radps;
  if (b.q0_rad > 0.0) {
    optimize::Rng rng = family_rng(stream_seed, kStart);
    p.q0_offset_rad.resize(dof);
    for (int i = 0; i < dof; ++i) p.q0_offset_rad(i) = symmetric(rng, b.q0_rad);
  }
  if (b.target_m > 0.0) {
    optimize::Rng rng = family_rng(stream_seed, kTarget);
    for (const auto& task : s.tasks)
      p.target_offset_m.push_back(task.type == TaskType::kCartesianPosition ? symmetric3(rng, b.target_m)
                                                                             : Eigen::Vector3d::Zero());
  }
  if (b.obstacle_m > 0.0) {
    optimize::Rng rng = family_rng(stream_seed, kObstacle);
    for (std::size_t i = 0; i < s.obstacles.size(); ++i) p.obstacle_offset_m.push_back(symmetric3(rng, b.obstacle_m));
  }
  if (b.torque_noise_Nm > 0.0) {
    p.torque_noise_Nm = b.torque_noise_Nm;
    p.noise_seed = family_rng(stream_seed, kNoise).next_u64();
  }
  if (b.delay > 0.0) p.delay = family_rng(stream_seed, kDelay).uniform() < b.delay;
  return p;
}

RobotModel perturbed_plant(const RobotModel& nominal, const Perturbation& p) {
  RobotModel plant = nominal;
  for (int i = 0; i < plant.dof(); ++i) {
    MassProperties mass = plant.body(i).mass;
    if (!p.mass_scale.empty()) {
      const double scale = p.mass_scale[static_cast<std::size_t>(i)];
      mass.mass_kg *= scale;
      mass.inertia_kgm2 *= scale;  // the same shape, uniformly denser or lighter
    }
    if (!p.com_offset_m.empty()) mass.com_m += p.com_offset_m[static_cast<std::size_t>(i)];
    plant.set_body_mass(i, mass);
  }
  return plant;
}

}  // namespace safeprio::engine
