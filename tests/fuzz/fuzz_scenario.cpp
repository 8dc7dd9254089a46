// libFuzzer target: the scenario parser on arbitrary text. Bad input must end
// in the documented ScenarioError (a std::invalid_argument), never a crash, a
// sanitizer finding or another exception.
#include "safeprio/engine/scenario/scenario.hpp"

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)safeprio::engine::parse_scenario(text, "fuzz.yaml", SAFEPRIO_FUZZ_DATA_DIR);
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
