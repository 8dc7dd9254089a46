#include "safeprio/engine/scenario/assets.hpp"

#include <cstdlib>
#include <stdexcept>
#include <system_error>

namespace safeprio::engine {

namespace fs = std::filesystem;

DataDir find_data_dir(const std::vector<fs::path>& candidates, const std::string& beside) {
  std::error_code ec;
  if (const char* env = std::getenv("SAFEPRIO_DATA_DIR"); env != nullptr && *env != '\0') {
    if (fs::is_directory(env, ec)) return {fs::path(env), {}};
    return {{}, std::string("SAFEPRIO_DATA_DIR='") + env + "' is not a directory"};
  }
  for (const fs::path& dir : candidates)
    if (fs::is_directory(dir, ec)) return {dir, {}};
  std::string looked;
  for (const fs::path& dir : candidates) looked += (looked.empty() ? "" : " nor ") + dir.string();
  return {{}, "no " + looked + " beside " + beside + "; set SAFEPRIO_DATA_DIR"};
}

std::string resolve_bundled(std::string& value, const std::string& kind, const std::string& extension,
                            const DataDir& data) {
  std::error_code ec;
  if (fs::is_regular_file(value, ec)) return {};
  if (value.find('/') != std::string::npos) return "'" + value + "': no such file";
  std::string why = data.why;
  if (!data.dir.empty()) {
    for (const fs::path& candidate : {data.dir / kind / (value + extension), data.dir / kind / value}) {
      if (fs::is_regular_file(candidate, ec)) {
        value = candidate.string();
        return {};
      }
    }
    why = "no " + (data.dir / kind / (value + extension)).string();
  }
  return "'" + value + "': no such file, nor a bundled " + kind + " name (" + why + ")";
}

std::string resolve_file_or_bundled(const std::string& value, const std::string& kind, const std::string& extension,
                                    const DataDir& data) {
  std::string resolved = value;
  const std::string error = resolve_bundled(resolved, kind, extension, data);
  if (error.empty()) return resolved;
  // A path or file name is left to its reader, which says why it cannot be opened.
  const bool bare_name = value.find('/') == std::string::npos &&
                         (value.size() < extension.size() ||
                          value.compare(value.size() - extension.size(), extension.size(), extension) != 0);
  if (bare_name) throw std::invalid_argument(error);
  return value;
}

}  // namespace safeprio::engine
