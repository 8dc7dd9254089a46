// Strict scenario parsing: duplicate keys and non-finite numbers are errors
// naming the file, the line and the key.
#include "engine/scenario_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

namespace safeprio::engine {
namespace {

using testing::edited;
using testing::parse_text;

std::string error_of(const std::string& text) {
  try {
    parse_text(text, "strict.yaml");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "(no error)";
}

int line_of(const std::string& text, const std::string& needle) {
  const auto at = text.find(needle);
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
}

TEST(StrictParsing, DuplicateKeysNameBothLines) {
  const std::string text = edited("rb1", "clearance: 0.01", "clearance: 0.01\n    clearance: 0.5");
  const int first = line_of(text, "clearance: 0.01");
  EXPECT_EQ(error_of(text), "strict.yaml:" + std::to_string(first + 1) +
                                ": constraints.obstacle_distance.clearance: duplicate key (first given at line " +
                                std::to_string(first) + ")");
}

TEST(StrictParsing, NonFiniteNumbersAreRejectedWithTheKey) {
  for (const char* bad : {".inf", "inf", "nan", "1e999", "-.inf"}) {
    const std::string message = error_of(edited("rb1", "kp: 70", std::string("kp: ") + bad));
    EXPECT_NE(message.find("strict.yaml:"), std::string::npos) << message;
    EXPECT_NE(message.find("kp"), std::string::npos) << message;
    EXPECT_NE(message.find("finite number"), std::string::npos) << bad << ": " << message;
  }
}

}  // namespace
}  // namespace safeprio::engine
