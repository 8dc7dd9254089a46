// An existing run is never replaced by accident: --out on a run directory is
// refused without --resume or --force, a second process on the same
// directory is refused while the first holds its lock, and a crashed
// holder's lock is taken over. Scenario names cannot escape runs/.
#include "common/command_run.hpp"
#include "engine/scenario_support.hpp"

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/file.h>
#include <fcntl.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace safeprio::engine {
namespace {

namespace fs = std::filesystem;
using safeprio::test::CommandRun;

fs::path root() { return fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "no_clobber"; }

fs::path write_scenario(const std::string& file, const std::string& text) {
  return testing::write_scenario_file(root() / file, text);
}

bool contains(const std::string& text, const std::string& needle) { return text.find(needle) != std::string::npos; }

TEST(NoClobber, ExistingRunIsRefusedUnlessResumeOrForce) {
  fs::remove_all(root() / "refuse");
  const fs::path scenario = write_scenario("refuse/short.yaml", testing::short_rb("rb1", "0.5"));
  const fs::path dir = root() / "refuse" / "run";
  const std::string run = "optimize " + scenario.string() + " --quiet --no-report --budget 8 --out " + dir.string();
  ASSERT_EQ(safeprio::test::run_safeprio(run).exit_code, 0);
  const std::string result = testing::read_text((dir / "result.json").string());
  const auto written = fs::last_write_time(dir / "result.json");

  const CommandRun again = safeprio::test::run_safeprio(run + " --seed 9");
  EXPECT_EQ(again.exit_code, 2) << again.output;
  EXPECT_TRUE(contains(again.output, dir.string() + ": holds a run already")) << again.output;
  EXPECT_TRUE(contains(again.output, "--force")) << again.output;
  EXPECT_EQ(testing::read_text((dir / "result.json").string()), result);
  EXPECT_EQ(fs::last_write_time(dir / "result.json"), written);

  const CommandRun forced = safeprio::test::run_safeprio(run + " --seed 9 --force");
  EXPECT_EQ(forced.exit_code, 0) << forced.output;
  EXPECT_NE(testing::read_text((dir / "result.json").string()), result);
  EXPECT_FALSE(fs::exists(dir / "lock"));
}

TEST(NoClobber, ASecondProcessIsRefusedAndAStaleLockIsTakenOver) {
  fs::remove_all(root() / "lock");
  const fs::path scenario = write_scenario("lock/short.yaml", testing::short_rb("rb1", "0.5"));
  const fs::path dir = root() / "lock" / "run";
  fs::create_directories(dir);
  const std::string run = "optimize " + scenario.string() + " --quiet --no-report --budget 8 --out " + dir.string();

  // Another process holds the lock (as a running safeprio does).
  const int fd = ::open((dir / "lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX), 0);
  ASSERT_EQ(::write(fd, "4242", 4), 4);
  const CommandRun refused = safeprio::test::run_safeprio(run);
  EXPECT_EQ(refused.exit_code, 2) << refused.output;
  EXPECT_TRUE(contains(refused.output, dir.string() + ": in use by another safeprio process (pid 4242")) << refused.output;
  EXPECT_FALSE(fs::exists(dir / "config.yaml"));
  ::close(fd);  // the holder dies: its lock file stays, the lock is free

  ASSERT_TRUE(fs::exists(dir / "lock"));
  const CommandRun taken = safeprio::test::run_safeprio(run);
  EXPECT_EQ(taken.exit_code, 0) << taken.output;
  EXPECT_TRUE(fs::exists(dir / "result.json"));
  EXPECT_FALSE(fs::exists(dir / "lock"));
}

TEST(NoClobber, ScenarioNameCannotEscapeTheRunsFolder) {
  fs::remove_all(root() / "name");
  const fs::path work = root() / "name" / "cwd" / "a";
  fs::create_directories(work);
  std::string text = testing::short_rb("rb1", "0.5");
  const std::string from = "name: rb1";
  ASSERT_NE(text.find(from), std::string::npos);
  text.replace(text.find(from), from.size(), "name: ../../x");
  const fs::path scenario = write_scenario("name/evil.yaml", text);
  const CommandRun r = safeprio::test::run_command("cd " + work.string() + " && " + SAFEPRIO_EXE + " optimize " +
                                                   scenario.string() + " --quiet --no-report --budget 8");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(work / "runs" / "_.._.._x" / "result.json")) << r.output;
  EXPECT_FALSE(fs::exists(root() / "name" / "x"));
  EXPECT_FALSE(fs::exists(root() / "name" / "cwd" / "x"));
}

}  // namespace
}  // namespace safeprio::engine
