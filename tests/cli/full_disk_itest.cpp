// A write that fails (a full disk) is an error: exit 74 with the file and
// the system's reason, and the files written before stay complete, so that a
// --resume once there is space again ends with the same files as a run that
// never failed. Two ways to fail a write: a small tmpfs (where the test may
// mount one, i.e. as root) and the SAFEPRIO_FAIL_WRITE injection seam
// (optimize/file_output.hpp), which works everywhere.
#include "common/command_run.hpp"
#include "engine/scenario_support.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/mount.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

namespace safeprio::engine {
namespace {

namespace fs = std::filesystem;
using safeprio::test::CommandRun;

constexpr int kWriteFailed = 74;

// One folder per test: ctest runs the tests of this file in parallel processes.
fs::path output_root() {
  return fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "full_disk" /
         ::testing::UnitTest::GetInstance()->current_test_info()->name();
}

fs::path write_scenario(const fs::path& path) {
  return testing::write_scenario_file(path, testing::short_rb("rb1", "0.5"));
}

std::map<std::string, std::string> directory_bytes(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    std::string text = testing::read_text(entry.path().string());
    if (entry.path().filename() == "result.json") {
      auto json = nlohmann::json::parse(text);
      json.erase("wall_s");
      json.erase("execution");
      json.erase("simulated_steps");  // counts steps redone after a crash (checkpoint.hpp)
      text = json.dump();
    }
    files[entry.path().filename().string()] = text;
  }
  return files;
}

bool contains(const std::string& text, const std::string& needle) { return text.find(needle) != std::string::npos; }

class FullDisk : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::remove_all(output_root());
    fs::create_directories(output_root());
    scenario_ = write_scenario(output_root() / "short.yaml");
    command_ = "optimize " + scenario_.string() + " --quiet --no-report --checkpoint-every 4 --budget 24 --reps 2 ";
    const CommandRun whole = safeprio::test::run_safeprio(command_ + "--out " + (output_root() / "whole").string());
    ASSERT_EQ(whole.exit_code, 0) << whole.output;
    expected_ = directory_bytes(output_root() / "whole");
  }

  fs::path scenario_;
  std::string command_;
  std::map<std::string, std::string> expected_;
};

// Each run file in turn fails to write; the run stops with 74 naming it and
// resumes to the uninterrupted run's files.
TEST_F(FullDisk, InjectedWriteFailureOfEachFileExits74AndResumeCompletesTheRun) {
  for (const char* file : {"config.yaml", "log.csv", "checkpoint.json", "result.json", "best_rollout.csv"}) {
    const fs::path dir = output_root() / (std::string("inject_") + file);
    const CommandRun failed = safeprio::test::run_command("SAFEPRIO_FAIL_WRITE=" + std::string(file) + " " +
                                                          SAFEPRIO_EXE + " " + command_ + "--out " + dir.string());
    EXPECT_EQ(failed.exit_code, kWriteFailed) << file << ":\n" << failed.output;
    EXPECT_TRUE(contains(failed.output, (dir / file).string())) << failed.output;
    EXPECT_TRUE(contains(failed.output, "No space left on device")) << failed.output;
    EXPECT_FALSE(contains(failed.output, "wrote ")) << failed.output;
    EXPECT_FALSE(fs::exists(dir / "result.json") && fs::exists(dir / "best_rollout.csv") &&
                 !fs::exists(dir / "checkpoint.json"))
        << file << ": a failed run must not look complete";
    const CommandRun resumed = safeprio::test::run_safeprio(command_ + "--resume " + dir.string());
    EXPECT_EQ(resumed.exit_code, 0) << file << ":\n" << resumed.output;
    EXPECT_EQ(directory_bytes(dir), expected_) << file;
  }
}

// A failed replacement leaves the previous complete file (here a baseline
// that --create --force could not replace).
TEST_F(FullDisk, InjectedFailureLeavesThePreviousFileIntact) {
  const std::string scenario_text = testing::read_text(scenario_.string());
  const fs::path baseline = output_root() / "baseline.json";
  ASSERT_EQ(safeprio::test::run_safeprio("regress " + baseline.string() + " --create " + scenario_.string()).exit_code,
            0);
  const std::string stored = testing::read_text(baseline.string());
  const CommandRun failed = safeprio::test::run_command("SAFEPRIO_FAIL_WRITE=baseline.json " + std::string(SAFEPRIO_EXE) +
                                                        " regress " + baseline.string() + " --create " +
                                                        scenario_.string() + " --force");
  EXPECT_EQ(failed.exit_code, kWriteFailed) << failed.output;
  EXPECT_TRUE(contains(failed.output, "baseline.json.tmp: cannot write: No space left on device")) << failed.output;
  EXPECT_EQ(testing::read_text(baseline.string()), stored);
  EXPECT_FALSE(fs::exists(baseline.string() + ".tmp"));
  EXPECT_EQ(testing::read_text(scenario_.string()), scenario_text);
}

// A real full disk: a tmpfs of 256 KiB with a filler file leaving less and
// less free space, so that the run meets ENOSPC at different files.
TEST_F(FullDisk, SmallTmpfsExits74AndResumeCompletesTheRunOnceThereIsSpace) {
  const fs::path mount_point = output_root() / "tmpfs";
  fs::create_directories(mount_point);
  if (::geteuid() != 0 || ::mount("tmpfs", mount_point.c_str(), "tmpfs", 0, "size=256k") != 0)
    GTEST_SKIP() << "cannot mount a tmpfs here (needs root); the injection tests cover the same paths";
  int failures = 0;
  for (int free_kib : {200, 120, 80, 48, 24, 8}) {
    for (const auto& entry : fs::directory_iterator(mount_point)) fs::remove_all(entry.path());
    const fs::path filler = mount_point / "filler";
    {
      std::ofstream out(filler, std::ios::binary);
      const std::string block(1024, 'x');
      for (int k = 0; k < 256 - free_kib; ++k) out << block;
    }
    const fs::path dir = mount_point / "run";
    const CommandRun r = safeprio::test::run_safeprio(command_ + "--out " + dir.string());
    if (r.exit_code == 0) {
      EXPECT_EQ(directory_bytes(dir), expected_) << free_kib << " KiB free";
      continue;
    }
    ++failures;
    EXPECT_EQ(r.exit_code, kWriteFailed) << free_kib << " KiB free:\n" << r.output;
    EXPECT_TRUE(contains(r.output, "No space left on device")) << r.output;
    EXPECT_TRUE(contains(r.output, mount_point.string())) << r.output;
    fs::remove(filler);
    if (!fs::exists(dir)) continue;  // not even the directory fitted
    const CommandRun resumed = safeprio::test::run_safeprio(command_ + "--resume " + dir.string());
    EXPECT_EQ(resumed.exit_code, 0) << free_kib << " KiB free:\n" << resumed.output;
    EXPECT_EQ(directory_bytes(dir), expected_) << free_kib << " KiB free";
  }
  ::umount(mount_point.c_str());
  EXPECT_GE(failures, 3) << "the tmpfs should have been too small for most runs";
}

}  // namespace
}  // namespace safeprio::engine
