// `safeprio optimize --mpi` under mpirun: the run directory is byte for byte
// the one of a run without MPI (result.json without its wall times and
// execution block, log.csv, best_rollout.csv) for 2 and 3 ranks, and bad
// input ends every rank with one message and exit status 2.
#include "common/command_run.hpp"
#include "engine/scenario_support.hpp"
#include "safeprio/engine/batch/mpi_cluster.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sys/wait.h>

namespace safeprio::engine {
namespace {

namespace fs = std::filesystem;

using safeprio::test::CommandRun;
CommandRun run(const std::string& command) { return safeprio::test::run_command(command); }

// CI runs as root in a container on one machine (docs/MPI.md): root must be
// allowed, more ranks than cores too, and shared memory without the
// cross-memory-attach copy that containers usually forbid.
std::string mpirun(int ranks) {
  return "OMPI_MCA_btl_vader_single_copy_mechanism=none mpirun --allow-run-as-root --oversubscribe --mca btl self,vader "
         "-n " + std::to_string(ranks) + " ";
}

bool have_mpirun() { return std::system("command -v mpirun > /dev/null 2>&1") == 0; }

fs::path out_dir(const std::string& name) {
  const fs::path dir = fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "mpi" / name;
  fs::remove_all(dir);
  fs::create_directories(dir.parent_path());
  return dir;
}

// A scenario file next to the bundled ones' robots (absolute URDF path).
fs::path write_scenario(const std::string& file, const std::string& text) {
  return testing::write_scenario_file(fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "mpi" / file, text);
}

std::string read(const fs::path& path) { return testing::read_text(path.string()); }

std::string result_without_timing(const fs::path& dir) {
  nlohmann::json json = nlohmann::json::parse(read(dir / "result.json"));
  json.erase("wall_s");
  json.erase("execution");
  for (auto& rep : json["repetitions"]) rep.erase("wall_s");
  return json.dump(1);
}

class MpiOptimize : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!mpi_built()) GTEST_SKIP() << "this build has no MPI (SAFEPRIO_WITH_MPI=OFF or no MPI library found)";
    if (!have_mpirun()) GTEST_SKIP() << "mpirun is not installed";
  }
};

TEST_F(MpiOptimize, RunDirectoryIsByteForByteTheSameWithTwoAndThreeRanksAndWithout) {
  // Two repetitions of the (1+1) method: batches of one candidate, several in
  // flight at once, so candidates of both repetitions travel to every rank.
  const fs::path scenario = write_scenario("short_rb1.yaml", testing::short_rb("rb1", "2"));
  const std::string args = " optimize " + scenario.string() +
                           " --budget 30 --reps 2 --seed 5 --threads 1 --quiet --no-report --out ";
  const fs::path plain = out_dir("plain");
  const CommandRun reference = run(std::string(SAFEPRIO_EXE) + args + plain.string());
  ASSERT_EQ(reference.exit_code, 0) << reference.output;
  const nlohmann::json plain_json = nlohmann::json::parse(read(plain / "result.json"));
  EXPECT_EQ(plain_json["execution"]["remote_slots"], 0);

  for (int ranks : {2, 3}) {
    SCOPED_TRACE(std::to_string(ranks) + " ranks");
    const fs::path dir = out_dir("ranks_" + std::to_string(ranks));
    const CommandRun r = run(mpirun(ranks) + SAFEPRIO_EXE + args + dir.string() + " --mpi");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    // Only rank 0 prints: one summary line and one "wrote" line.
    EXPECT_EQ(r.output.find("rb1 with"), r.output.rfind("rb1 with")) << r.output;
    EXPECT_NE(r.output.find("wrote " + dir.string()), std::string::npos) << r.output;
    EXPECT_EQ(result_without_timing(dir), result_without_timing(plain));
    EXPECT_EQ(read(dir / "log.csv"), read(plain / "log.csv"));
    EXPECT_EQ(read(dir / "best_rollout.csv"), read(plain / "best_rollout.csv"));
    const nlohmann::json json = nlohmann::json::parse(read(dir / "result.json"));
    EXPECT_EQ(json["execution"]["threads"], 1);
    EXPECT_EQ(json["execution"]["remote_slots"], ranks - 1);
  }
}

// Short rb1_robust (K = 8) with `options`, plain and under 2 ranks: the run
// directories must be the same (result.json without timing, log.csv and the
// rollout files). Returns the MPI run's output.
std::string robust_run_under_two_ranks(const std::string& name, const std::string& options) {
  const fs::path scenario = write_scenario(name + ".yaml", testing::short_rb("rb1_robust", "1"));
  const std::string args = " optimize " + scenario.string() + options + " --threads 1 --quiet --no-report --out ";
  const fs::path plain = out_dir(name + "_plain");
  const CommandRun reference = run(std::string(SAFEPRIO_EXE) + args + plain.string());
  EXPECT_EQ(reference.exit_code, 0) << reference.output;
  const fs::path dir = out_dir(name + "_ranks_2");
  const CommandRun r = run(mpirun(2) + SAFEPRIO_EXE + args + dir.string() + " --mpi");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  if (reference.exit_code != 0 || r.exit_code != 0) return r.output;
  EXPECT_EQ(result_without_timing(dir), result_without_timing(plain));
  for (const char* file : {"log.csv", "best_rollout.csv", "robust_rollouts.csv"})
    EXPECT_EQ(read(dir / file), read(plain / file)) << file;
  return r.output;
}

// A robust scenario (K = 8 perturbed rollouts per candidate): the ranks share
// the single rollouts (candidate, k) of the candidates of both repetitions;
// the files are those of a plain run.
TEST_F(MpiOptimize, RobustRunIsTheSameWithTwoRanksAndWithout) {
  robust_run_under_two_ranks("robust", " --budget 8 --reps 2");
}

// One repetition of the (1+1) method asks for one candidate at a time: with
// the work units (candidate, rollout k), rank 1 runs some of that candidate's
// K = 8 rollouts (rank 0 says how many in its "mpi:" line), and the run is
// still byte for byte the plain one, chunked early stop included.
TEST_F(MpiOptimize, OnePlusOneRobustRunSpreadsOneCandidatesRolloutsOverTheRanks) {
  const std::string output = robust_run_under_two_ranks("robust11", " --budget 6 --reps 1");
  const auto at = output.find("mpi: ");
  ASSERT_NE(at, std::string::npos) << output;
  EXPECT_NE(output.find(" 0 candidates, ", at), std::string::npos) << "robust work goes as single rollouts:\n" << output;
  const auto rank1 = output.find("(rank 1: ", at);
  ASSERT_NE(rank1, std::string::npos) << output;
  EXPECT_GT(std::stol(output.substr(rank1 + 9)), 0) << output;
}

TEST_F(MpiOptimize, BadScenarioEndsEveryRankWithOneMessageAndExitTwo) {
  const fs::path scenario =
      write_scenario("bad_rb1.yaml", testing::edited("rb1", "clearance: 0.01", "clearence: 0.01"));
  const fs::path dir = out_dir("bad");
  const CommandRun r = run(mpirun(3) + SAFEPRIO_EXE + " optimize " + scenario.string() +
                           " --threads 1 --quiet --no-report --mpi --out " + dir.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  const std::string needle = "constraints.obstacle_distance.clearence";
  const auto first = r.output.find(needle);
  ASSERT_NE(first, std::string::npos) << r.output;
  EXPECT_EQ(first, r.output.rfind(needle)) << "printed more than once:\n" << r.output;
  EXPECT_FALSE(fs::exists(dir)) << "no rank may start the run";
}

TEST_F(MpiOptimize, InfeasibleStartFoundOnRankZeroStopsTheWorkersWithExitTwo) {
  // Only rank 0 rolls the start out; the workers must still leave, with its status.
  const fs::path scenario = write_scenario(
      "infeasible_rb1.yaml", testing::edited("rb1", "start: [0, 0, 0, 0, 0, 14, 14, 14, 14, 14, 0, 0, 0, 0, 0]",
                                             "start: 14"));
  const CommandRun r = run(mpirun(2) + "timeout 120 " + SAFEPRIO_EXE + " optimize " + scenario.string() +
                           " --threads 1 --quiet --no-report --mpi --out " + out_dir("infeasible").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  const std::string needle = "infeasible start for cmaes11-constrained";
  const auto first = r.output.find(needle);
  ASSERT_NE(first, std::string::npos) << r.output;
  EXPECT_EQ(first, r.output.rfind(needle)) << r.output;
}

TEST_F(MpiOptimize, RanksWithDifferentScenariosRefuseToStart) {
  // MPMD launch: rank 1 gets another budget, as if its copy of the file differed.
  const fs::path scenario = write_scenario("mismatch_rb1.yaml", testing::short_rb("rb1", "2"));
  const fs::path dir = out_dir("mismatch");
  const std::string args = " optimize " + scenario.string() + " --threads 1 --quiet --no-report --mpi --out " +
                           dir.string();
  const std::string command = mpirun(1) + SAFEPRIO_EXE + args + " --budget 10 : -n 1 " + SAFEPRIO_EXE + args +
                              " --budget 11";
  const CommandRun r = run(command);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  const std::string needle = "rank 1 has another scenario or safeprio version than rank 0";
  const auto first = r.output.find(needle);
  ASSERT_NE(first, std::string::npos) << r.output;
  EXPECT_EQ(first, r.output.rfind(needle)) << r.output;
  EXPECT_FALSE(fs::exists(dir)) << "no rank may start the run";
}

// A 2-rank run of short RB1 (`episode_s` episodes, two repetitions of 100
// evaluations) stopped by the shell command `stop` once its first checkpoint
// is written ($pid is mpirun's process), then resumed under MPI: it must end
// with the files of an uninterrupted plain run. Returns the stopped run's
// output (with "exit=STATUS").
std::string stop_and_resume(const std::string& name, const std::string& episode_s, const std::string& stop) {
  const fs::path scenario = write_scenario(name + "_rb1.yaml", testing::short_rb("rb1", episode_s));
  const std::string args = " optimize " + scenario.string() + " --budget 100 --reps 2 --seed 7 --quiet --no-report ";
  const fs::path whole = out_dir(name + "_whole"), split = out_dir(name + "_split");
  EXPECT_EQ(run(std::string(SAFEPRIO_EXE) + args + "--threads 1 --out " + whole.string()).exit_code, 0);

  const std::string start = mpirun(2) + SAFEPRIO_EXE + args + "--mpi --threads 1 --checkpoint-every 10 --out " +
                            split.string();
  const CommandRun stopped = run("sh -c '" + start + " & pid=$!; while [ ! -f " + (split / "checkpoint.json").string() +
                                 " ]; do sleep 0.01; done; " + stop + "; wait $pid; echo exit=$?'");
  EXPECT_FALSE(fs::exists(split / "result.json")) << stopped.output;
  if (fs::exists(split / "result.json")) return stopped.output;

  const CommandRun resumed = run(mpirun(2) + SAFEPRIO_EXE + args + "--mpi --threads 1 --resume " + split.string());
  EXPECT_EQ(resumed.exit_code, 0) << resumed.output;
  if (resumed.exit_code != 0) return stopped.output;
  EXPECT_EQ(result_without_timing(split), result_without_timing(whole));
  EXPECT_EQ(read(split / "log.csv"), read(whole / "log.csv"));
  EXPECT_EQ(read(split / "best_rollout.csv"), read(whole / "best_rollout.csv"));
  EXPECT_EQ(nlohmann::json::parse(read(split / "result.json"))["execution"]["resumes"], 1);
  return stopped.output;
}

// Ctrl-C on mpirun reaches every rank as SIGTERM: the workers keep serving
// until rank 0 has checkpointed at its next iteration boundary, and the run
// resumed under MPI ends with the files of an uninterrupted plain run.
// mpirun (OpenMPI 4.1) passes the signal on up to about 2 s later (measured:
// a run interrupted 0.05 s after its first checkpoint stopped 2.0 s after the
// kill), so the run must outlast that: 10 s episodes make it about 5 s long.
TEST_F(MpiOptimize, InterruptedRunCheckpointsAndResumesToThePlainRunsFiles) {
  const std::string output = stop_and_resume("sigint", "10", "kill -INT $pid");
  EXPECT_NE(output.find("interrupted by signal 15; checkpoint written to"), std::string::npos) << output;
}

// The stop file needs no signal, so mpirun's delay does not apply: a run of
// 2 s episodes (about 1 s long, which Ctrl-C under mpirun would not stop)
// stops at its next iteration boundary after RUN/STOP appears, removes the
// file, exits 75, and resumes to the files of an uninterrupted plain run.
TEST_F(MpiOptimize, StopFileStopsTheRunAtOnceAndItResumesToThePlainRunsFiles) {
  const fs::path stop = fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "mpi" / "stopfile_split" / "STOP";
  const std::string output = stop_and_resume("stopfile", "2", "touch " + stop.string());
  EXPECT_NE(output.find("evaluations by the stop file " + stop.string() + " (removed)"), std::string::npos) << output;
  EXPECT_NE(output.find("exit=75"), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(stop));
  const auto at = output.find("stopped after ");
  ASSERT_NE(at, std::string::npos) << output;
  EXPECT_LT(std::stol(output.substr(at + 14)), 150) << "the stop came late:\n" << output;
}

TEST(MpiCli, PlainRunNeedsNoMpirunAndPrintsNoMpiWarnings) {
  const fs::path scenario = write_scenario("plain_rb1.yaml", testing::short_rb("rb1", "0.5"));
  const CommandRun r = run(std::string(SAFEPRIO_EXE) + " optimize " + scenario.string() +
                           " --budget 4 --threads 1 --quiet --no-report --out " + out_dir("no_mpi").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  for (const char* word : {"MPI", "PMIx", "vader"}) EXPECT_EQ(r.output.find(word), std::string::npos) << r.output;
}

}  // namespace
}  // namespace safeprio::engine
