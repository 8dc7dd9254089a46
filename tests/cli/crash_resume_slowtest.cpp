// kill -9 at random (seeded) instants of a real `safeprio optimize`, then
// `--resume`: every run directory must end with the same files, byte for
// byte, as an uninterrupted run (result.json without its timing and
// execution figures). docs/RELIABILITY.md describes the guarantee.
#include "common/command_run.hpp"
#include "engine/scenario_support.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace safeprio::engine {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

fs::path output_root() { return fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "crash_resume"; }

fs::path write_scenario(const std::string& file, const std::string& text) {
  return testing::write_scenario_file(output_root() / file, text);
}

std::vector<std::string> split_words(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

// Starts SAFEPRIO_EXE with `args` (stdout/stderr to `log`), returns its pid.
pid_t spawn(const std::string& args, const fs::path& log) {
  std::vector<std::string> words = split_words(args);
  words.insert(words.begin(), SAFEPRIO_EXE);
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::FILE* out = std::freopen(log.c_str(), "a", stdout);
    if (out != nullptr) ::dup2(::fileno(stdout), STDERR_FILENO);
    std::vector<char*> argv;
    for (auto& w : words) argv.push_back(w.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

// The run directory's files and their bytes; result.json without the fields
// that may differ between runs of the same experiment.
std::map<std::string, std::string> directory_bytes(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    std::string text = testing::read_text(entry.path().string());
    if (name == "result.json") {
      auto json = nlohmann::json::parse(text);
      json.erase("wall_s");
      json.erase("execution");
      json.erase("simulated_steps");  // counts steps redone after a crash (checkpoint.hpp)
      text = json.dump();
    }
    files[name] = text;
  }
  return files;
}

struct CrashFigures {
  int killed_while_running = 0;  ///< kills that hit a live process
  int equal = 0;                 ///< run directories equal to the reference after --resume
};

// Kills `runs` runs of `command` (without --out) at instants drawn from
// [0, 0.9·T] (T: the shorter of two uninterrupted runs), resumes each, compares.
CrashFigures kill_and_resume(const std::string& name, const std::string& command, int runs, unsigned seed) {
  const fs::path root = output_root() / name;
  fs::remove_all(root);
  fs::create_directories(root);
  const fs::path reference = root / "reference";
  auto t0 = Clock::now();
  const safeprio::test::CommandRun whole = safeprio::test::run_safeprio(command + " --out " + reference.string());
  double reference_s = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_EQ(whole.exit_code, 0) << whole.output;
  const auto expected = directory_bytes(reference);
  // T is the shorter of two uninterrupted runs: on a machine whose load
  // drops after the first, instants drawn from a slow T would mostly fall
  // after the killed runs had already finished.
  t0 = Clock::now();
  const safeprio::test::CommandRun timing = safeprio::test::run_safeprio(command + " --out " + (root / "timing").string());
  reference_s = std::min(reference_s, std::chrono::duration<double>(Clock::now() - t0).count());
  EXPECT_EQ(timing.exit_code, 0) << timing.output;
  fs::remove_all(root / "timing");

  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> instant(0.0, 0.9 * reference_s);
  CrashFigures figures;
  for (int k = 0; k < runs; ++k) {
    const fs::path dir = root / ("killed_" + std::to_string(k));
    const fs::path log = root / ("killed_" + std::to_string(k) + ".txt");
    const double at_s = instant(rng);
    const pid_t pid = spawn(command + " --out " + dir.string(), log);
    std::this_thread::sleep_for(std::chrono::duration<double>(at_s));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    const bool hit = WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
    figures.killed_while_running += hit ? 1 : 0;
    // A kill before the directory existed leaves nothing to resume.
    const std::string again = fs::exists(dir) ? " --resume " + dir.string() : " --out " + dir.string();
    const safeprio::test::CommandRun resumed = safeprio::test::run_safeprio(command + again);
    EXPECT_EQ(resumed.exit_code, 0) << "killed at " << at_s << " s:\n" << testing::read_text(log.string()) << "\n"
                                    << resumed.output;
    const auto actual = directory_bytes(dir);
    std::vector<std::string> names, expected_names;
    for (const auto& [file, bytes] : actual) names.push_back(file);
    for (const auto& [file, bytes] : expected) expected_names.push_back(file);
    EXPECT_EQ(names, expected_names) << "killed at " << at_s << " s";
    const bool same = actual == expected;
    EXPECT_TRUE(same) << "killed at " << at_s << " s: files differ from the uninterrupted run";
    figures.equal += same ? 1 : 0;
  }
  std::cout << name << ": reference " << reference_s << " s, " << runs << " kills, " << figures.killed_while_running
            << " hit a running process, " << figures.equal << " resumed to equal files\n";
  return figures;
}

std::string command_for(const std::string& file, const std::string& options) {
  const fs::path scenario = write_scenario(file, testing::short_rb("rb1", "0.5"));
  return "optimize " + scenario.string() + " --quiet --no-report --checkpoint-every 4 " + options;
}

TEST(CrashResume, OneRepetitionKilledAtRandomInstantsResumesToTheSameFiles) {
  const CrashFigures f = kill_and_resume("one_rep", command_for("one_rep.yaml", "--budget 40 --reps 1 --threads 1"),
                                         16, 13);
  EXPECT_GE(f.killed_while_running, 8);
  EXPECT_EQ(f.equal, 16);
}

// result.json is written before audit.json: a kill between the two leaves a
// complete run without its audit, which the resume writes, byte for byte.
TEST(CrashResume, AKillBetweenResultAndAuditIsCompletedByTheResume) {
  const fs::path root = output_root() / "audit_gap";
  fs::remove_all(root);
  const std::string command = command_for("audit_gap.yaml", "--budget 8 --reps 1 --threads 1");
  const fs::path dir = root / "run";
  const safeprio::test::CommandRun first = safeprio::test::run_safeprio(command + " --out " + dir.string());
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const auto expected = directory_bytes(dir);
  ASSERT_EQ(expected.count("audit.json"), 1u);
  fs::remove(dir / "audit.json");
  const safeprio::test::CommandRun resumed = safeprio::test::run_safeprio(command + " --resume " + dir.string());
  EXPECT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_TRUE(directory_bytes(dir) == expected) << resumed.output;
  // A complete, audited run is left as it is.
  const safeprio::test::CommandRun again = safeprio::test::run_safeprio(command + " --resume " + dir.string());
  EXPECT_EQ(again.exit_code, 0) << again.output;
  EXPECT_TRUE(directory_bytes(dir) == expected);
}

TEST(CrashResume, SeveralRepetitionsKilledAtRandomInstantsResumeToTheSameFiles) {
  const CrashFigures f = kill_and_resume(
      "three_reps", command_for("three_reps.yaml", "--algo cmaes --budget 24 --reps 3 --threads 2"), 16, 31);
  EXPECT_GE(f.killed_while_running, 8);
  EXPECT_EQ(f.equal, 16);
}

}  // namespace
}  // namespace safeprio::engine
