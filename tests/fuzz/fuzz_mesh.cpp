// libFuzzer target: the mesh loader (assimp import, vertex checks). The first
// byte picks the file type (STL, OBJ, COLLADA), the rest is the file; bad
// input must end in std::invalid_argument.
#include "safeprio/engine/model/mesh.hpp"

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const char* const kExtensions[] = {".stl", ".obj", ".dae"};
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("safeprio_fuzz_mesh_" + std::to_string(::getpid()) + kExtensions[data[0] % 3]))
                               .string();
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
  try {
    (void)safeprio::engine::load_mesh(path, Eigen::Vector3d::Ones());
  } catch (const std::invalid_argument&) {
  }
  std::filesystem::remove(path);
  return 0;
}
