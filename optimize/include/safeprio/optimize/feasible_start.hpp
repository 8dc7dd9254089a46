// Feasible start points for problems that publish none.
#pragma once

#include "safeprio/optimize/problem.hpp"

#include <optional>

namespace safeprio::optimize {

/// Deterministic search for a feasible point of `problem` inside its box.
///
/// Projects the box centre c onto the feasible set: minimizes the box-scaled
/// distance Σ_i ((x_i − c_i)/width_i)² subject to g_j(x) + m_j <= 0 and the box
/// with NLopt's COBYLA (derivative-free; initial step 0.1 × width, started at
/// c). The margins m_j = 1e-3 · (1 + |g_j(c)|) pull the point strictly inside
/// so that a stochastic method does not start on a boundary; the result is
/// accepted whenever it satisfies g_j <= 0 itself (the margin may be too wide
/// for thin feasible sets such as g06's), else a second pass without margins
/// is tried. Returns nullopt when neither pass ends feasible within
/// `max_evaluations` evaluations each.
std::optional<Eigen::VectorXd> find_feasible_start(const Problem& problem,
                                                   long max_evaluations = 20000);

/// The problem's published start if it has one, else find_feasible_start();
/// throws std::invalid_argument naming the problem when none is found.
Eigen::VectorXd feasible_start(const Problem& problem);

}  // namespace safeprio::optimize
