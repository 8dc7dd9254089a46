// Factories of the methods compiled into safeprio::optimize.
//
// The registry (optimizer.cpp) registers these explicitly on first use: a
// static library drops object files nobody references, so self-registering
// static initializers would silently lose methods. To add a built-in method,
// declare its factory here and add one row to kBuiltinOptimizers in
// optimizer.cpp.
#pragma once

#include "safeprio/optimize/optimizer.hpp"

#include <memory>

namespace safeprio::optimize::detail {

std::unique_ptr<Optimizer> make_cmaes_optimizer(const OptimizerSettings& settings);
std::unique_ptr<Optimizer> make_cmaes_vanilla_optimizer(const OptimizerSettings& settings);
std::unique_ptr<Optimizer> make_cmaes_adaptive_optimizer(const OptimizerSettings& settings);
std::unique_ptr<Optimizer> make_cmaes11_constrained_optimizer(const OptimizerSettings& settings);
std::unique_ptr<Optimizer> make_cmaes11_restarts_optimizer(const OptimizerSettings& settings);  // cmaes11_restarts.cpp
std::unique_ptr<Optimizer> make_cmaes11_calibrated_optimizer(const OptimizerSettings& settings);  // cmaes11_calibrated.cpp
std::unique_ptr<Optimizer> make_slsqp_optimizer(const OptimizerSettings& settings);  // slsqp.cpp
std::unique_ptr<Optimizer> make_safe_cmaes_optimizer(const OptimizerSettings& settings);  // safe_cmaes.cpp
std::unique_ptr<Optimizer> make_safe_trust_optimizer(const OptimizerSettings& settings);  // safe_cmaes.cpp

}  // namespace safeprio::optimize::detail
