// One URDF, one verdict: a robot whose link 'upper' (no check point, no
// constraint uses it) has a broken visual mesh is refused with the same
// message and exit 2 by every command that reads the robot: model, optimize,
// simulate, replay, report, validate and bench robot. The same commands on
// the same files before the mesh broke succeed (exit 0), so the mesh is the
// only cause. A mesh that is absent rather than wrong is refused alike,
// except by `report`, which reads result files and draws the run without its
// robot when the robot's files are not on this machine (docs/ROBOTS.md).
#include "common/command_run.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace safeprio::cli {
namespace {

namespace fs = std::filesystem;
using test::CommandRun;
using test::run_safeprio;

const fs::path kCorpus = fs::path(SAFEPRIO_SOURCE_DIR) / "tests" / "corpus";

std::string read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

void write(const fs::path& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

// `text` with every `from` replaced by `to` (at least one must occur).
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  if (text.find(from) == std::string::npos) throw std::logic_error("test fixture: '" + from + "' not found");
  for (auto at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  return text;
}

struct Fixture {
  fs::path work, urdf, scenario, robust, run;
};

// A valid two-link robot with a visual mesh on link 'upper', its scenario
// (plus a robust copy for `validate`) and a run directory made from them.
Fixture make_fixture(const std::string& name) {
  Fixture f;
  f.work = fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "one_verdict" / name;
  fs::remove_all(f.work);
  fs::create_directories(f.work);
  f.urdf = f.work / "robot.urdf";
  fs::copy_file(kCorpus / "valid" / "cube.stl", f.work / "link.stl");
  write(f.urdf, replaced(read(kCorpus / "valid" / "two_link.urdf"),
                         "</inertial>\n    <collision><origin xyz=\"0 0 0.25\"/>",
                         "</inertial>\n    <visual><geometry><mesh filename=\"link.stl\"/></geometry></visual>\n"
                         "    <collision><origin xyz=\"0 0 0.25\"/>"));
  std::string text = read(kCorpus / "valid" / "two_link_scenario.yaml");
  text = replaced(text, "{urdf}", f.urdf.string());
  text = replaced(text, "{meshes}", (kCorpus / "mesh").string());
  f.scenario = f.work / "two_link.yaml";
  write(f.scenario, text);
  f.robust = f.work / "two_link_robust.yaml";
  write(f.robust, replaced(text, "repetitions: 1", "robustness:\n  rollouts: 2\n  mass: 0.1\nrepetitions: 1"));
  f.run = f.work / "run";
  const CommandRun r = run_safeprio("optimize " + f.scenario.string() + " --quiet --no-report --threads 1 --out " +
                                    f.run.string());
  if (r.exit_code != 0) throw std::runtime_error("the fixture's run failed: " + r.output);
  return f;
}

// Every command that reads the robot, writing below `out` (a fresh name per call).
std::vector<std::string> commands(const Fixture& f, const std::string& out) {
  const fs::path o = f.work / out;
  const std::string result = (f.run / "result.json").string();
  return {"model " + f.urdf.string(),
          "optimize " + f.scenario.string() + " --quiet --no-report --threads 1 --out " + (o / "run").string(),
          "simulate " + f.scenario.string() + " --params 0,0,0,0 --out " + (o / "series.csv").string(),
          "replay " + f.scenario.string() + " --result " + result,
          "report " + f.run.string() + " --quiet",
          "validate " + f.robust.string() + " --result " + result + " --samples 2 --threads 1 --out " +
              (o / "validate").string(),
          "bench robot --scenarios " + f.scenario.string() +
              " --algos cmaes11-constrained --reps 1 --budget 2 --threads 1 --out " + (o / "bench").string()};
}

TEST(OneVerdict, ABrokenMeshOfAnUncheckedLinkIsRefusedAlikeByEveryCommand) {
  const Fixture f = make_fixture("broken");
  for (const auto& command : commands(f, "good")) {
    const CommandRun r = run_safeprio(command);
    EXPECT_EQ(r.exit_code, 0) << "safeprio " << command << "\n" << r.output;
  }
  // The mesh breaks: the bytes of no STL file.
  fs::copy_file(kCorpus / "mesh" / "02_garbage.stl", f.work / "link.stl", fs::copy_options::overwrite_existing);
  for (const auto& command : commands(f, "bad")) {
    const CommandRun r = run_safeprio(command);
    EXPECT_EQ(r.exit_code, 2) << "safeprio " << command << "\n" << r.output;
    EXPECT_NE(r.output.find("robot.urdf: link 'upper' <visual> <mesh filename=\"link.stl\">"), std::string::npos)
        << "safeprio " << command << "\n" << r.output;
    EXPECT_NE(r.output.find("not an STL file"), std::string::npos) << "safeprio " << command << "\n" << r.output;
  }
}

TEST(OneVerdict, AnAbsentMeshIsRefusedByEveryCommandButReportWhichDrawsWithoutTheRobot) {
  const Fixture f = make_fixture("absent");
  fs::remove(f.work / "link.stl");
  for (const auto& command : commands(f, "bad")) {
    const CommandRun r = run_safeprio(command);
    const bool report = command.rfind("report ", 0) == 0;
    EXPECT_EQ(r.exit_code, report ? 0 : 2) << "safeprio " << command << "\n" << r.output;
    const std::string text = report ? read(f.run / "report.md") : r.output;
    EXPECT_NE(text.find("link.stl' does not exist"), std::string::npos) << "safeprio " << command << "\n" << text;
  }
}

}  // namespace
}  // namespace safeprio::cli
