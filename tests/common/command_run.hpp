// Runs a shell command (usually the safeprio executable) and captures its
// exit code and combined stdout/stderr, for the CLI tests.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

namespace safeprio::test {

struct CommandRun {
  int exit_code = -1;  ///< -1 when the command could not start or was killed by a signal
  std::string output;  ///< stdout and stderr
};

inline CommandRun run_command(const std::string& command) {
  CommandRun r;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return r;
  char buffer[4096];
  while (const std::size_t n = std::fread(buffer, 1, sizeof buffer, pipe)) r.output.append(buffer, n);
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// The file's bytes ("" when it cannot be read).
inline std::string read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

/// CSV text with the last column of every line removed (e.g. a wall time,
/// before comparing two runs bitwise).
inline std::string without_last_column(const std::string& csv) {
  std::stringstream in(csv);
  std::string line, out;
  while (std::getline(in, line)) out += line.substr(0, line.rfind(',')) + "\n";
  return out;
}

/// A run with stdout and stderr captured apart.
struct SplitRun {
  int exit_code = -1;
  std::string out, err;
};

/// Runs `command`, its stdout and stderr kept in `stem`.stdout / .stderr.
inline SplitRun run_split(const std::string& command, const std::filesystem::path& stem) {
  std::filesystem::create_directories(stem.parent_path());
  const std::string out = stem.string() + ".stdout", err = stem.string() + ".stderr";
  const int status = std::system((command + " > \"" + out + "\" 2> \"" + err + "\"").c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read_bytes(out), read_bytes(err)};
}

#ifdef SAFEPRIO_EXE
/// `safeprio ARGS`.
inline CommandRun run_safeprio(const std::string& args) { return run_command(std::string(SAFEPRIO_EXE) + " " + args); }
#endif

#ifdef SAFEPRIO_BINARY_DIR
/// An empty folder build/test-output/cli/COMMAND/NAME for one CLI test.
inline std::filesystem::path cli_test_dir(const std::string& command, const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(SAFEPRIO_BINARY_DIR) / "test-output" / "cli" / command / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}
#endif

}  // namespace safeprio::test
