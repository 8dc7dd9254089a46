// Runs a shell command (usually the safeprio executable) and captures its
// exit code and combined stdout/stderr, for the CLI tests.
#pragma once

#include <cstdio>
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

#ifdef SAFEPRIO_EXE
/// `safeprio ARGS`.
inline CommandRun run_safeprio(const std::string& args) { return run_command(std::string(SAFEPRIO_EXE) + " " + args); }
#endif

}  // namespace safeprio::test
