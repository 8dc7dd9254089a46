// One perturbed robot and task of a scenario's robustness section
// (domain randomization; docs/ROBUSTNESS.md has every distribution).
//
// A Perturbation is drawn from one 64-bit stream seed and nothing else, so
// rollout k of a candidate sees the same robot whichever thread, rank or
// order runs it. Each family draws from its own generator (seeded from the
// stream seed and the family), so switching one family on or off leaves the
// draws of the others unchanged. A family whose magnitude is 0 draws nothing
// and changes nothing: its rollout is the nominal one bit for bit.
#pragma once

#include "safeprio/engine/model/robot_model.hpp"
#include "safeprio/engine/scenario/scenario.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace safeprio::engine {

/// Seed streams that never share a seed: the rollouts an optimization trains
/// on, and the fresh ones `safeprio validate` checks a solution on.
enum class PerturbationDomain : std::uint64_t { kTraining = 0x545241494e494e47ULL, kValidation = 0x56414c4944415445ULL };

/// The stream seed of perturbation `index` of `domain` for robustness.seed `seed`.
std::uint64_t perturbation_seed(std::uint64_t seed, PerturbationDomain domain, std::uint64_t index);

struct Perturbation {
  std::vector<double> mass_scale;              ///< per body: mass and inertia factor (empty: nominal)
  std::vector<Eigen::Vector3d> com_offset_m;   ///< per body, body frame (empty: nominal)
  Eigen::VectorXd joint_damping_Nms;           ///< per joint (empty: none)
  Eigen::VectorXd joint_friction_Nm;           ///< per joint Coulomb level (empty: none)
  double friction_velocity_radps = 0.05;
  Eigen::VectorXd q0_offset_rad;               ///< per joint (empty: none)
  std::vector<Eigen::Vector3d> target_offset_m;    ///< per task; cartesian_position only (empty: none)
  std::vector<Eigen::Vector3d> obstacle_offset_m;  ///< per obstacle; planes use x as the offset shift
  double torque_noise_Nm = 0.0;                ///< σ per joint and step
  std::uint64_t noise_seed = 0;                ///< the torque-noise generator's seed for the rollout
  bool delay = false;                          ///< apply each torque one control step late

  /// True when the simulated plant differs from the controller's model.
  bool changes_plant() const { return !mass_scale.empty() || !com_offset_m.empty(); }
  /// True when nothing is perturbed: the rollout is the nominal one.
  bool nominal() const {
    return !changes_plant() && joint_damping_Nms.size() == 0 && joint_friction_Nm.size() == 0 &&
           q0_offset_rad.size() == 0 && target_offset_m.empty() && obstacle_offset_m.empty() &&
           !(torque_noise_Nm > 0.0) && !delay;
  }
};

/// Draws one perturbation of `scenario` (a robot of `dof` joints, one body
/// per joint) from `stream_seed`, as scenario.robustness describes.
Perturbation sample_perturbation(const Scenario& scenario, int dof, std::uint64_t stream_seed);

/// The robot Bullet simulates under `p`: a copy of `nominal` with each
/// body's mass and inertia scaled and its centre of mass moved.
RobotModel perturbed_plant(const RobotModel& nominal, const Perturbation& p);

}  // namespace safeprio::engine
