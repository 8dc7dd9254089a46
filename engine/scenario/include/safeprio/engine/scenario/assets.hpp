// Bundled assets (robots, scenarios, baselines, schemas) in a data directory
// found at run time: $SAFEPRIO_DATA_DIR when set, else share/safeprio of the
// prefix the program runs from (the executable's, for the CLI; the Python
// module's, for `import safeprio`). Never a path compiled into a binary, so
// an installed prefix (or an unpacked .deb) can be moved.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace safeprio::engine {

/// Where the assets are, or why they were not found.
struct DataDir {
  std::filesystem::path dir;  ///< empty when not found
  std::string why;            ///< what was looked at, when not found
};

/// $SAFEPRIO_DATA_DIR when set (an error when it is no directory), else the
/// first of `candidates` that is a directory. `beside` names what the
/// candidates are relative to, for the message ("the executable").
DataDir find_data_dir(const std::vector<std::filesystem::path>& candidates, const std::string& beside);

/// Empty when `value` is an existing file or names a bundled asset (then
/// `value` is rewritten to the file DATA/<kind>/NAME<extension> or
/// DATA/<kind>/NAME), else why not, naming both places looked at.
std::string resolve_bundled(std::string& value, const std::string& kind, const std::string& extension,
                            const DataDir& data);

/// resolve_bundled outside option parsing: a bare NAME that resolves to
/// nothing throws std::invalid_argument; a path (or NAME<extension>) that is
/// no file is returned unchanged for its reader to report.
std::string resolve_file_or_bundled(const std::string& value, const std::string& kind, const std::string& extension,
                                    const DataDir& data);

}  // namespace safeprio::engine
