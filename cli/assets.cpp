#include "assets.hpp"

#include <cstdlib>
#include <stdexcept>
#include <system_error>

namespace safeprio::cli {

namespace fs = std::filesystem;

fs::path data_dir(std::string* why) {
  std::error_code ec;
  if (const char* env = std::getenv("SAFEPRIO_DATA_DIR"); env != nullptr && *env != '\0') {
    if (fs::is_directory(env, ec)) return fs::path(env);
    if (why) *why = std::string("SAFEPRIO_DATA_DIR='") + env + "' is not a directory";
    return {};
  }
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) {
    if (why) *why = "cannot locate the executable (/proc/self/exe): " + ec.message() + "; set SAFEPRIO_DATA_DIR";
    return {};
  }
  const fs::path dir = exe.parent_path().parent_path() / "share" / "safeprio";
  if (fs::is_directory(dir, ec)) return dir;
  if (why) *why = "no " + dir.string() + " beside the executable; set SAFEPRIO_DATA_DIR";
  return {};
}

namespace {
// Empty when `value` resolves (and then rewritten to the file), else why not.
std::string resolve(std::string& value, const std::string& kind, const std::string& extension) {
  std::error_code ec;
  if (fs::is_regular_file(value, ec)) return {};
  if (value.find('/') != std::string::npos) return "'" + value + "': no such file";
  std::string why;
  const fs::path data = data_dir(&why);
  if (!data.empty()) {
    for (const fs::path& candidate : {data / kind / (value + extension), data / kind / value}) {
      if (fs::is_regular_file(candidate, ec)) {
        value = candidate.string();
        return {};
      }
    }
    why = "no " + (data / kind / (value + extension)).string();
  }
  return "'" + value + "': no such file, nor a bundled " + kind + " name (" + why + ")";
}
}  // namespace

std::string resolve_file_or_bundled(const std::string& value, const std::string& kind, const std::string& extension) {
  std::string resolved = value;
  const std::string error = resolve(resolved, kind, extension);
  if (error.empty()) return resolved;
  // A path or file name is left to its reader, which says why it cannot be opened.
  const bool bare_name = value.find('/') == std::string::npos &&
                         (value.size() < extension.size() ||
                          value.compare(value.size() - extension.size(), extension.size(), extension) != 0);
  if (bare_name) throw std::invalid_argument(error);
  return value;
}

CLI::Validator file_or_bundled(const std::string& kind, const std::string& extension) {
  return CLI::Validator([kind, extension](std::string& value) { return resolve(value, kind, extension); },
                        "FILE|NAME");
}

CLI::Option* add_scenario_argument(CLI::App& app, std::string& scenario, const std::string& description) {
  return app.add_option("scenario", scenario, description)
      ->required()
      ->transform(file_or_bundled("scenarios", ".yaml"));
}

}  // namespace safeprio::cli
