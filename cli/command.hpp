// The subcommand table of the safeprio executable.
//
// Each subcommand lives in its own cmd_<name>.cpp file: an options struct, a
// setup function that declares the options on a CLI11 subcommand, and a run
// function that calls into a library. A file registers itself with a
// `CommandRegistrar` at static-initialization time, so adding a subcommand
// never touches main.cpp.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace safeprio::cli {

/// Exit codes shared by every subcommand.
enum ExitCode : int {
  kSuccess = 0,      ///< the command did what was asked
  kCheckFailed = 1,  ///< ran fine, but a check (regression, tolerance) failed
  kBadInput = 2,     ///< bad usage or bad input (file, option value, model)
  kWriteFailed = 74,  ///< an output file could not be written (sysexits.h EX_IOERR: disk full, read-only, ...)
};

/// --threads N as run: N capped at engine::max_thread_count(), with a note on
/// stderr when capped (results do not depend on the thread count).
int capped_threads(int requested);

/// What a subcommand's setup leaves behind: the action to run once parsed.
using RunFunction = std::function<int()>;

struct Command {
  std::string name;
  std::string description;
  /// Declares the options on `sub` and returns the function that runs it.
  std::function<RunFunction(CLI::App& sub)> setup;
};

std::vector<Command>& command_table();

struct CommandRegistrar {
  explicit CommandRegistrar(Command command) { command_table().push_back(std::move(command)); }
};

}  // namespace safeprio::cli
