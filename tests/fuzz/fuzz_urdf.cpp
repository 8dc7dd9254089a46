// libFuzzer target: the URDF loader (XML, tree, limits, inertias, collision
// shapes; meshes resolve next to the seed corpus) on arbitrary text. Bad input
// must end in ModelError (a std::invalid_argument).
#include "safeprio/engine/model/urdf_loader.hpp"

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)safeprio::engine::load_urdf_string(text, "fuzz.urdf", SAFEPRIO_FUZZ_DATA_DIR, {});
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
