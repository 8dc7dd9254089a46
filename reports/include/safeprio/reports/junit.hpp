// JUnit XML, the test-result format CI systems show (GitHub Actions
// reporters, GitLab's artifacts:reports:junit, Jenkins). safeprio writes it
// for `regress --junit` and `bench analytic --junit`; the schema it follows is
// assets/schemas/junit.xsd (docs/CI.md).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace safeprio::reports {

struct JunitCase {
  std::string classname;  ///< the group, e.g. the baseline "rb1" or "bench.g07"
  std::string name;       ///< the check, e.g. "replay" or the algorithm
  double time_s = 0.0;
  bool failed = false;
  std::string message;  ///< one line: what failed (the failure's message attribute)
  std::string details;  ///< more text inside <failure>, or <system-out> when passed
};

struct JunitSuite {
  std::string name;
  std::string timestamp;  ///< ISO 8601 UTC ("2026-12-13T04:30:00Z"), or empty
  std::vector<JunitCase> cases;
};

/// The document: <testsuites> with one <testsuite> per suite; counts summed.
std::string junit_xml(const std::vector<JunitSuite>& suites);
/// Writes junit_xml(suites) to `file` (creating its folder); throws
/// std::runtime_error naming the file when it cannot be written.
void write_junit(const std::filesystem::path& file, const std::vector<JunitSuite>& suites);

}  // namespace safeprio::reports
