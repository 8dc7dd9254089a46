// JSON helpers for the tests that compare outputs of two executions.
#pragma once

#include <nlohmann/json.hpp>

namespace safeprio::test {

/// Removes every "wall_s" key, at any depth: the only fields allowed to differ between executions.
inline void strip_wall_time(nlohmann::json& j) {
  if (j.is_object()) {
    j.erase("wall_s");
    for (auto& [key, value] : j.items()) strip_wall_time(value);
  } else if (j.is_array()) {
    for (auto& value : j) strip_wall_time(value);
  }
}

}  // namespace safeprio::test
