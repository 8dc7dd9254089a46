#include "safeprio/engine/scenario/params.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace safeprio::engine {

Eigen::VectorXd checked_params(const Scenario& s, const std::vector<double>& values, const std::string& source) {
  if (static_cast<long>(values.size()) != s.parameter_count())
    throw std::invalid_argument(source + ": expected " + std::to_string(s.parameter_count()) + " parameters (" +
                                std::to_string(s.tasks.size()) + " tasks x " + std::to_string(s.priorities.rbf_per_task) +
                                " RBFs), got " + std::to_string(values.size()));
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double v = values[i];
    if (std::isfinite(v) && v >= s.priorities.lower && v <= s.priorities.upper) continue;
    std::ostringstream message;
    message << source << "[" << i << "]: " << v << " is outside the search box [" << s.priorities.lower << ", "
            << s.priorities.upper << "] (priorities.lower, priorities.upper of " << s.source_file << ")";
    throw std::invalid_argument(message.str());
  }
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

}  // namespace safeprio::engine
