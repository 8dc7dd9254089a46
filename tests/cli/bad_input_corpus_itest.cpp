// The bad-input corpus: every case of tests/corpus/cases.tsv runs the real
// executable on one bad file or argument list and must
// - exit with the listed status (2: bad input), not crash,
// - say which file (its name) and which key or element is wrong: every
//   listed fragment occurs in the output,
// - leave the earlier outputs of its folder as they were (same files, same
//   bytes, nothing added).
// Kinds (the case's folder): scenario, urdf, mesh, meshlink, cli, checkpoint,
// baseline, result. Meshlink cases are URDFs with a fault in a mesh of a link
// no constraint uses, run through `optimize` on valid/two_link_scenario.yaml. Checkpoint cases replace (or merge-patch, *.patch.json) the
// checkpoint of a genuinely stopped run and resume it; baseline cases
// merge-patch the bundled rb1 baseline.
#include "common/command_run.hpp"

#include <gtest/gtest.h>

#include <unistd.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace safeprio::cli {
namespace {

namespace fs = std::filesystem;

const fs::path kCorpus = fs::path(SAFEPRIO_SOURCE_DIR) / "tests" / "corpus";
fs::path root() { return fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "bad_input_corpus"; }

struct Case {
  std::string file;  ///< relative to tests/corpus, e.g. scenario/01_duplicate_key.yaml
  int exit_code = 2;
  std::string command;
  std::vector<std::string> fragments;

  std::string kind() const { return file.substr(0, file.find('/')); }
  std::string stem() const {
    std::string name = fs::path(file).filename().string();
    return name.substr(0, name.find('.'));
  }
  bool patch() const { return file.size() > 11 && file.compare(file.size() - 11, 11, ".patch.json") == 0; }
};

// Test names and failure messages show the case's file, not its bytes.
void PrintTo(const Case& c, std::ostream* out) { *out << c.file; }

std::vector<std::string> split(const std::string& line, char separator) {
  std::vector<std::string> parts;
  std::stringstream in(line);
  for (std::string part; std::getline(in, part, separator);) parts.push_back(part);
  return parts;
}

std::vector<Case> load_cases() {
  std::ifstream in(kCorpus / "cases.tsv");
  std::vector<Case> cases;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    const auto parts = split(line, '\t');
    if (parts.size() < 4) throw std::runtime_error("cases.tsv: too few columns: " + line);
    Case c;
    c.file = parts[0];
    c.exit_code = std::stoi(parts[1]);
    c.command = parts[2];
    c.fragments.assign(parts.begin() + 3, parts.end());
    cases.push_back(c);
  }
  return cases;
}

std::string read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

void write(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

void replace_all(std::string& text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
}

// Every file below `dir` with its bytes.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    files[fs::relative(entry.path(), dir).string() + (entry.is_directory() ? "/" : "")] =
        entry.is_regular_file() ? read(entry.path()) : std::string();
  return files;
}

fs::path valid_scenario() { return kCorpus / "valid" / "short_rb1.yaml"; }

// A run stopped after its first evaluations: what the checkpoint cases resume.
// One per process: ctest runs the cases in parallel processes, which must not
// remove each other's run.
const fs::path& stopped_run() {
  static const fs::path dir = [] {
    const fs::path run = root() / ("stopped-" + std::to_string(::getpid())) / "run";
    fs::remove_all(run.parent_path());
    const auto r = test::run_safeprio("optimize " + valid_scenario().string() +
                                      " --quiet --no-report --budget 8 --stop-after 4 --out " + run.string());
    if (r.exit_code != 75 || !fs::exists(run / "checkpoint.json"))
      throw std::runtime_error("could not make the stopped run: " + r.output);
    return run;
  }();
  return dir;
}

class BadInputCorpus : public ::testing::TestWithParam<Case> {};

TEST_P(BadInputCorpus, ExitsWithAMessageNamingFileAndKeyAndTouchesNoEarlierOutput) {
  const Case& c = GetParam();
  const fs::path work = root() / c.kind() / c.stem();
  fs::remove_all(work);
  // Earlier outputs: a run directory and a time series the command could overwrite.
  write(work / "earlier" / "config.yaml", "name: earlier\n");
  write(work / "earlier" / "result.json", "{\"best_fitness\": -0.25}\n");
  write(work / "series.csv", "t,q0\n0,0\n");

  fs::path case_file = kCorpus / c.file;
  std::string command = c.command;
  if (c.kind() == "checkpoint") {
    fs::copy(stopped_run(), work / "run", fs::copy_options::recursive);
    const fs::path checkpoint = work / "run" / "checkpoint.json";
    if (c.patch()) {
      nlohmann::json j = nlohmann::json::parse(read(checkpoint));
      j.merge_patch(nlohmann::json::parse(read(case_file)));
      write(checkpoint, j.dump() + "\n");
    } else {
      write(checkpoint, read(case_file));
    }
    case_file = checkpoint;
    if (command == "-") command = "optimize {scenario} --quiet --no-report --budget 8 --resume {work}/run";
  } else if (c.kind() == "baseline") {
    nlohmann::json j = nlohmann::json::parse(read(fs::path(SAFEPRIO_SOURCE_DIR) / "assets" / "baselines" / "rb1.json"));
    j["scenario"] = valid_scenario().string();
    const fs::path baseline = work / (c.stem() + ".json");
    if (c.patch()) {
      j.merge_patch(nlohmann::json::parse(read(case_file)));
      write(baseline, j.dump(2) + "\n");
    } else {
      write(baseline, read(case_file));
    }
    case_file = baseline;
    if (command == "-") command = "regress {case} --replay-only --out {work}/regress";
  } else if (c.kind() == "meshlink") {
    // A valid scenario on the case's URDF: the fault is in a mesh of a link
    // that no constraint uses, and must be refused all the same.
    std::string text = read(kCorpus / "valid" / "two_link_scenario.yaml");
    replace_all(text, "{urdf}", case_file.string());
    replace_all(text, "{meshes}", (kCorpus / "mesh").string());
    write(work / "scenario.yaml", text);
    if (command == "-") command = "optimize {work}/scenario.yaml --quiet --no-report --budget 2 --out {work}/run";
  } else if (command == "-") {
    if (c.kind() == "scenario") command = "optimize {case} --quiet --no-report --budget 2 --out {work}/run";
    else if (c.kind() == "urdf") command = "model {case}";
    else FAIL() << c.file << ": no default command for kind " << c.kind();
  }
  replace_all(command, "{case}", case_file.string());
  replace_all(command, "{dir}", (kCorpus / c.file).parent_path().string());
  replace_all(command, "{work}", work.string());
  replace_all(command, "{scenario}", valid_scenario().string());

  const auto before = snapshot(work);
  const test::CommandRun r = test::run_safeprio(command);
  EXPECT_EQ(r.exit_code, c.exit_code) << "safeprio " << command << "\n" << r.output;
  for (const auto& fragment : c.fragments)
    EXPECT_NE(r.output.find(fragment), std::string::npos)
        << "missing '" << fragment << "' in the output of safeprio " << command << ":\n" << r.output;
  // The message names the file (CLI cases: the option, a fragment above).
  if (c.kind() != "cli") {
    EXPECT_NE(r.output.find(fs::path(c.kind() == "mesh" ? c.file : case_file.string()).filename().string()),
              std::string::npos)
        << "the message does not name the file:\n" << r.output;
  }
  EXPECT_EQ(r.output.find("terminate called"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("bad_alloc"), std::string::npos) << "a raw allocator message:\n" << r.output;
  // Under ASan/UBSan (ci/sanitize.sh) a finding is a failure of its own.
  for (const char* report : {"ERROR: AddressSanitizer", "ERROR: LeakSanitizer", "runtime error:"})
    EXPECT_EQ(r.output.find(report), std::string::npos) << r.output;
  EXPECT_EQ(snapshot(work), before) << "safeprio " << command << " changed its folder's earlier outputs";
}

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  std::string name = info.param.kind() + "_" + info.param.stem();
  for (char& ch : name)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return name;
}

INSTANTIATE_TEST_SUITE_P(Cases, BadInputCorpus, ::testing::ValuesIn(load_cases()), case_name);

TEST(BadInputCorpusSize, HoldsAtLeastSixtyCasesOverEveryKind) {
  const auto cases = load_cases();
  EXPECT_GE(cases.size(), 60u);
  std::map<std::string, int> per_kind;
  for (const auto& c : cases) {
    ++per_kind[c.kind()];
    EXPECT_TRUE(fs::exists(kCorpus / c.file)) << c.file;
  }
  for (const char* kind : {"scenario", "urdf", "mesh", "cli", "checkpoint", "baseline", "result"})
    EXPECT_GE(per_kind[kind], 5) << kind;
}

// Every seed of the fuzz suite (tests/fuzz/corpus/<target>/) through the
// command that reads that kind of file: whatever the verdict (0, 1 or 2),
// the output has no raw allocator message and no uncaught exception. The
// corpus cases above check the same on their error paths.
class FuzzSeeds : public ::testing::TestWithParam<std::string> {};

TEST_P(FuzzSeeds, ReachTheCommandsWithoutARawAllocatorMessage) {
  const fs::path seed = fs::path(SAFEPRIO_SOURCE_DIR) / "tests" / "fuzz" / "corpus" / GetParam();
  const std::string target = fs::path(GetParam()).parent_path().string();
  const fs::path work = root() / "fuzz_seeds" / (target + "_" + seed.filename().string());
  fs::remove_all(work);
  fs::create_directories(work);
  std::string command;
  if (target == "scenario") {
    command = "start " + seed.string() + " --budget 1 --threads 1 --out " + (work / "start.yaml").string();
  } else if (target == "urdf") {
    command = "model " + seed.string();
  } else if (target == "mesh") {
    // As fuzz_mesh: the first byte picks the file type, the rest is the file.
    const std::string bytes = read(seed);
    ASSERT_FALSE(bytes.empty());
    static const char* const kExtensions[] = {".stl", ".obj", ".dae"};
    const std::string mesh = "seed" + std::string(kExtensions[static_cast<unsigned char>(bytes[0]) % 3]);
    write(work / mesh, bytes.substr(1));
    std::string urdf = read(kCorpus / "valid" / "two_link.urdf");
    replace_all(urdf, "<geometry><box size=\"0.05 0.05 0.5\"/></geometry>",
                "<geometry><mesh filename=\"" + mesh + "\"/></geometry>");
    write(work / "seed.urdf", urdf);
    command = "model " + (work / "seed.urdf").string();
  } else if (target == "checkpoint") {
    fs::copy(stopped_run(), work / "run", fs::copy_options::recursive);
    write(work / "run" / "checkpoint.json", read(seed));
    command = "optimize " + valid_scenario().string() + " --quiet --no-report --budget 8 --resume " + (work / "run").string();
  } else if (target == "baseline") {
    command = "regress " + seed.string() + " --replay-only --out " + (work / "regress").string();
  } else {
    FAIL() << "no command for fuzz target " << target;
  }
  const test::CommandRun r = test::run_safeprio(command);
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 1 || r.exit_code == 2 || r.exit_code == 75)
      << "safeprio " << command << "\n" << r.output;
  EXPECT_EQ(r.output.find("bad_alloc"), std::string::npos) << "safeprio " << command << "\n" << r.output;
  EXPECT_EQ(r.output.find("terminate called"), std::string::npos) << r.output;
}

std::vector<std::string> fuzz_seeds() {
  std::vector<std::string> seeds;
  const fs::path corpus = fs::path(SAFEPRIO_SOURCE_DIR) / "tests" / "fuzz" / "corpus";
  for (const auto& target : fs::directory_iterator(corpus))
    for (const auto& file : fs::directory_iterator(target.path()))
      seeds.push_back(target.path().filename().string() + "/" + file.path().filename().string());
  std::sort(seeds.begin(), seeds.end());
  return seeds;
}

std::string seed_name(const ::testing::TestParamInfo<std::string>& info) {
  std::string name = info.param;
  for (char& ch : name)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return name;
}

INSTANTIATE_TEST_SUITE_P(Seeds, FuzzSeeds, ::testing::ValuesIn(fuzz_seeds()), seed_name);

// A scenario far larger than any real one (51 MB) is refused by its size,
// before the YAML parser spends minutes and gigabytes on it.
TEST(BadInputLimits, AHugeScenarioIsRefusedByItsSize) {
  const fs::path dir = root() / "limits";
  fs::remove_all(dir);
  std::string text = read(valid_scenario());
  text += "# " + std::string(51u << 20, 'x') + "\n";
  write(dir / "huge.yaml", text);
  const test::CommandRun r =
      test::run_safeprio("optimize " + (dir / "huge.yaml").string() + " --quiet --no-report --out " + (dir / "run").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("huge.yaml: " + std::to_string(text.size()) + " bytes; a scenario file may have at most 4194304 bytes"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(dir / "run"));
  fs::remove(dir / "huge.yaml");
}

// A baseline far larger than any real one (17 MB of white space after a
// valid one) is refused by its size before the JSON parser builds it.
TEST(BadInputLimits, AHugeBaselineIsRefusedByItsSize) {
  const fs::path dir = root() / "limits_baseline";
  fs::remove_all(dir);
  std::string text = read(fs::path(SAFEPRIO_SOURCE_DIR) / "assets" / "baselines" / "rb1.json");
  text += std::string(17u << 20, ' ');
  write(dir / "huge.json", text);
  const test::CommandRun r = test::run_safeprio("regress " + (dir / "huge.json").string() + " --replay-only --out " +
                                                (dir / "regress").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("huge.json: " + std::to_string(text.size()) +
                          " bytes; a baseline file may have at most 16777216 bytes"),
            std::string::npos)
      << r.output;
  fs::remove(dir / "huge.json");
}

}  // namespace
}  // namespace safeprio::cli
