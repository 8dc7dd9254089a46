// libFuzzer target: the checkpoint reader (JSON, then every field checked).
// Bad input must end in a JSON parse error or CheckpointError.
#include "safeprio/engine/experiment/checkpoint.hpp"

#include "fuzz_json_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return safeprio::fuzz::fuzz_json_reader(data, size, [](const nlohmann::json& json) {
    (void)safeprio::engine::checkpoint_from_json(json, "fuzz/checkpoint.json");
  });
}
