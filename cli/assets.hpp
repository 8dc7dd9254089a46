// Where the executable finds its bundled assets (robots, scenarios,
// baselines, schemas): $SAFEPRIO_DATA_DIR when set, else share/safeprio
// beside the executable's bin/ directory — the installed prefix, or the build
// tree, which mirrors it. Never a path compiled into the binary, so an
// installed prefix (or an unpacked .deb) can be moved.
#pragma once

#include <CLI/CLI.hpp>

#include <filesystem>
#include <string>

namespace safeprio::cli {

/// The data directory; empty when neither $SAFEPRIO_DATA_DIR nor
/// <exe>/../share/safeprio exists. `why` (if given) says what was looked at.
std::filesystem::path data_dir(std::string* why = nullptr);

/// A file argument that may also name a bundled asset: an existing file is
/// kept as given; otherwise NAME resolves to DATA/<kind>/NAME<extension>
/// (or DATA/<kind>/NAME). E.g. `safeprio optimize rb1` runs
/// share/safeprio/scenarios/rb1.yaml. Fails naming both places looked at.
CLI::Validator file_or_bundled(const std::string& kind, const std::string& extension);
/// A subcommand's required positional "scenario" argument into `scenario`: a
/// scenario file, or a bundled scenario's name (file_or_bundled("scenarios", ".yaml")).
CLI::Option* add_scenario_argument(CLI::App& app, std::string& scenario, const std::string& description);
/// The same resolution outside option parsing: a bare NAME that resolves to
/// nothing throws std::invalid_argument; a path (or NAME<extension>) that is
/// no file is returned unchanged for its reader to report.
std::string resolve_file_or_bundled(const std::string& value, const std::string& kind, const std::string& extension);

}  // namespace safeprio::cli
