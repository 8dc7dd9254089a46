// Option keys shared by the CMA-ES variants (internal).
#pragma once

#include "optimizer_common.hpp"

namespace safeprio::optimize::detail {

/// Options of `method`: the CMA-ES keys plus the policy's `extra` keys; unknown keys are rejected.
Options cmaes_options(const OptimizerSettings& settings, const std::string& method,
                      const std::vector<std::string>& extra);

}  // namespace safeprio::optimize::detail
