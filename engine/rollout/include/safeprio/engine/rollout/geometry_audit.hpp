// The whole-geometry audit of one solution (docs/GEOMETRY.md): re-simulates
// the nominal rollout and measures, at the start state and after every
// control step, the signed distance of every body's collision shapes to
// every obstacle (and of the scenario's self-collision pairs), keeping each
// pair's closest approach and when it happened. It does not depend on which
// constraints the scenario has: a solution safe at its check points whose
// forearm passes through the wall shows up here.
#pragma once

#include "safeprio/engine/scenario/scenario_model.hpp"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <limits>
#include <string>
#include <vector>

namespace safeprio::engine {

/// The closest approach of one pair over the rollout.
struct ClosestApproach {
  std::string link;      ///< the body's URDF link (the base: its root link)
  std::string joint;     ///< the body's joint ("" for the base)
  std::string other;     ///< the obstacle, or the other link of a self pair
  double distance_m = std::numeric_limits<double>::infinity();  ///< signed: < 0 penetration
  double time_s = 0.0;   ///< when it happened
  Eigen::Vector3d on_robot_m = Eigen::Vector3d::Zero();  ///< witness point then (world)
};

struct GeometryAudit {
  std::vector<ClosestApproach> obstacles;  ///< every body with shapes × every obstacle
  std::vector<ClosestApproach> self;       ///< the scenario's self-collision pairs
  std::vector<std::string> not_checked;    ///< moving bodies without collision shapes
  double fitness = 0.0;                    ///< φ of the audited rollout
  int violated = 0;                        ///< its violated constraints (of the scenario's own)
  int constraints = 0;
  std::string status;
  int states = 0;                          ///< states measured (start + steps)

  /// A pair at distance ≤ 0: the geometry touches or penetrates.
  bool touches() const;
  /// The smallest obstacle distance (nullptr without obstacles/shapes).
  const ClosestApproach* closest() const;
  nlohmann::json json() const;
  /// One line for a terminal or report: "geometry clear: closest r_hand to wall 12.3 mm at t = 3.1 s"
  /// or "GEOMETRY TOUCHES: …".
  std::string summary() const;
};

/// Audits `params` on `model`, which must have its geometry
/// (ScenarioModel(scenario, true)); throws std::invalid_argument otherwise.
GeometryAudit audit_geometry(const ScenarioModel& model, const Eigen::VectorXd& params);

}  // namespace safeprio::engine
