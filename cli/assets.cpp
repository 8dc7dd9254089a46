#include "assets.hpp"

#include "safeprio/engine/scenario/assets.hpp"

#include <cstdlib>
#include <system_error>

namespace safeprio::cli {

namespace fs = std::filesystem;

namespace {
engine::DataDir find_data() {
  std::error_code ec;
  const char* env = std::getenv("SAFEPRIO_DATA_DIR");
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec && (env == nullptr || *env == '\0'))
    return {{}, "cannot locate the executable (/proc/self/exe): " + ec.message() + "; set SAFEPRIO_DATA_DIR"};
  return engine::find_data_dir({exe.parent_path().parent_path() / "share" / "safeprio"}, "the executable");
}
}  // namespace

fs::path data_dir(std::string* why) {
  engine::DataDir data = find_data();
  if (why && data.dir.empty()) *why = data.why;
  return data.dir;
}

std::string resolve_file_or_bundled(const std::string& value, const std::string& kind, const std::string& extension) {
  return engine::resolve_file_or_bundled(value, kind, extension, find_data());
}

CLI::Validator file_or_bundled(const std::string& kind, const std::string& extension) {
  return CLI::Validator(
      [kind, extension](std::string& value) { return engine::resolve_bundled(value, kind, extension, find_data()); },
      "FILE|NAME");
}

CLI::Option* add_scenario_argument(CLI::App& app, std::string& scenario, const std::string& description) {
  return app.add_option("scenario", scenario, description)
      ->required()
      ->transform(file_or_bundled("scenarios", ".yaml"));
}

}  // namespace safeprio::cli
