// libFuzzer target: the regression-baseline reader (JSON, then every field
// checked). Bad input must end in a JSON parse error or BaselineError.
#include "safeprio/engine/experiment/regression.hpp"

#include "fuzz_json_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return safeprio::fuzz::fuzz_json_reader(data, size, [](const nlohmann::json& json) {
    (void)safeprio::engine::baseline_from_json(json, "fuzz/baseline.json");
  });
}
