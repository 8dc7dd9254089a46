// libFuzzer target: the checkpoint reader (JSON, then every field checked).
// Bad input must end in a JSON parse error or CheckpointError.
#include "safeprio/engine/experiment/checkpoint.hpp"

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception&) {  // a parse error or a number out of range
    return 0;
  }
  try {
    (void)safeprio::engine::checkpoint_from_json(json, "fuzz/checkpoint.json");
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
