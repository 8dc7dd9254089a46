// The CI templates a team copies (ci/github/*.yml, ci/gitlab-ci.yml): they
// parse as YAML, have the structure their CI system needs, every repository
// path and script they name exists, every `safeprio` subcommand and option
// they use is one the executable accepts, and every JUnit file they upload is
// one their commands write. The same for the commands in ci/nightly.sh.
#include "common/command_run.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

namespace safeprio::cli {
namespace {

namespace fs = std::filesystem;
const fs::path kSource = SAFEPRIO_SOURCE_DIR;

// Every scalar of the document (keys too), in document order.
void scalars(const YAML::Node& node, std::vector<std::string>& out) {
  if (node.IsScalar()) out.push_back(node.as<std::string>());
  else if (node.IsSequence()) {
    for (const auto& item : node) scalars(item, out);
  } else if (node.IsMap()) {
    for (const auto& kv : node) {
      scalars(kv.first, out);
      scalars(kv.second, out);
    }
  }
}

// Shell-style wildcard match of one file name ('*' only).
bool wildcard(const std::string& pattern, const std::string& name) {
  std::string re;
  for (const char c : pattern) {
    if (c == '*') re += ".*";
    else if (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-') re += c;
    else re += std::string("\\") + c;
  }
  return std::regex_match(name, std::regex(re));
}

// Repository paths named in `text`: ci/..., assets/..., docs/..., tests/..., cmake/...
std::set<std::string> repo_paths(const std::string& text) {
  std::set<std::string> out;
  const std::regex path(R"((?:^|[\s"'=:(])((?:ci|assets|docs|tests|cmake)/[A-Za-z0-9_.*/-]+))");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), path); it != std::sregex_iterator(); ++it) {
    out.insert((*it)[1].str());
  }
  return out;
}

void expect_exists(const std::string& p, const std::string& where) {
  if (p.find('*') == std::string::npos) {
    EXPECT_TRUE(fs::exists(kSource / p)) << where << " names " << p << ", which is not in the repository";
    return;
  }
  const fs::path rel(p);
  const fs::path dir = kSource / rel.parent_path();
  ASSERT_TRUE(fs::is_directory(dir)) << where << " names " << p << ": no directory " << rel.parent_path();
  int matches = 0;
  for (const auto& e : fs::directory_iterator(dir)) matches += wildcard(rel.filename().string(), e.path().filename().string());
  EXPECT_GT(matches, 0) << where << " names " << p << ", which matches no file";
}

struct Invocation {
  std::string sub;
  std::vector<std::string> options;
};

// `safeprio SUB [SUBSUB] --opt ...` in a command text (bin/safeprio or "$safeprio").
std::vector<Invocation> invocations(const std::string& text) {
  std::vector<Invocation> out;
  std::string joined = std::regex_replace(text, std::regex(R"(\\\n)"), " ");
  std::istringstream lines(joined);
  std::string line;
  const std::regex call(R"((?:bin/safeprio|"\$safeprio")\s+([a-z]+)(.*))");
  while (std::getline(lines, line)) {
    std::smatch m;
    if (!std::regex_search(line, m, call)) continue;
    Invocation inv{m[1].str(), {}};
    std::string rest = m[2].str();
    if (const auto end = rest.find_first_of("|;&"); end != std::string::npos) rest = rest.substr(0, end);
    std::istringstream words(rest);
    std::string w;
    bool first = true;
    while (words >> w) {
      if (first && inv.sub == "bench" && (w == "analytic" || w == "robot")) inv.sub = "bench " + w;
      first = false;
      if (w.rfind("--", 0) == 0) inv.options.push_back(w.substr(0, w.find('=')));
    }
    out.push_back(inv);
  }
  return out;
}

void expect_accepted(const Invocation& inv, const std::string& where) {
  const auto help = safeprio::test::run_safeprio(inv.sub + " --help");
  ASSERT_EQ(help.exit_code, 0) << where << ": `safeprio " << inv.sub << "` is not a subcommand:\n" << help.output;
  for (const auto& opt : inv.options) {
    EXPECT_NE(help.output.find(opt), std::string::npos)
        << where << ": `safeprio " << inv.sub << "` has no option " << opt << ":\n" << help.output;
  }
}

std::string read_all(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Checks shared by all templates; returns the text of every scalar, one per line.
std::string check_template(const std::string& file) {
  SCOPED_TRACE(file);
  YAML::Node doc;
  try {
    doc = YAML::LoadFile((kSource / file).string());
  } catch (const YAML::Exception& e) {
    ADD_FAILURE() << file << ": not valid YAML: " << e.what();
    return {};
  }
  std::vector<std::string> all;
  scalars(doc, all);
  std::string text;
  for (const auto& s : all) text += s + "\n";
  for (const auto& p : repo_paths(text)) expect_exists(p, file);
  const auto calls = invocations(text);
  for (const auto& inv : calls) expect_accepted(inv, file);
  // Every JUnit report it keeps is written by one of its commands.
  const std::regex junit(R"(--junit\s+(\S+))"), ctest(R"(--output-junit\s+(\S+))");
  std::set<std::string> written;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), junit); it != std::sregex_iterator(); ++it) written.insert((*it)[1]);
  for (auto it = std::sregex_iterator(text.begin(), text.end(), ctest); it != std::sregex_iterator(); ++it)
    written.insert("build/" + (*it)[1].str());  // ctest writes it relative to the build directory
  std::istringstream tokens(text);
  std::string token;
  int kept = 0;
  while (tokens >> token) {
    // Paths of kept JUnit files (a command's own argument has no folder or is in `written`).
    if (token.size() < 9 || token.compare(token.size() - 9, 9, "junit.xml") != 0 || token.find('/') == std::string::npos)
      continue;
    if (token.rfind("runs/nightly/", 0) == 0) continue;  // written by ci/nightly.sh, checked below
    EXPECT_TRUE(written.count(token)) << file << " keeps " << token << ", which none of its commands writes";
    ++kept;
  }
  if (text.find("bash ci/nightly.sh") == std::string::npos) {
    EXPECT_GT(kept, 0) << file << " keeps no JUnit file";
  }
  return text;
}

TEST(CiTemplates, GithubPullRequestBuildsTestsAndReplaysTheBaselines) {
  const std::string text = check_template("ci/github/pull-request.yml");
  const YAML::Node doc = YAML::LoadFile((kSource / "ci/github/pull-request.yml").string());
  ASSERT_TRUE(doc["on"]["pull_request"]) << "runs on pull requests";
  ASSERT_TRUE(doc["jobs"].IsMap());
  for (const auto& job : doc["jobs"]) {
    ASSERT_TRUE(job.second["steps"].IsSequence());
    for (const auto& step : job.second["steps"]) EXPECT_TRUE(step["run"] || step["uses"]) << "a step runs or uses something";
  }
  EXPECT_NE(text.find("bash ci/install-deps.sh"), std::string::npos);
  EXPECT_NE(text.find("ctest --test-dir build"), std::string::npos);
  EXPECT_NE(text.find("regress assets/baselines/*.json --replay-only --junit"), std::string::npos);
  EXPECT_NE(text.find("actions/cache"), std::string::npos) << "keeps a build cache";
}

TEST(CiTemplates, GithubNightlyRunsNightlyShAndKeepsItsOutput) {
  const std::string text = check_template("ci/github/nightly.yml");
  const YAML::Node doc = YAML::LoadFile((kSource / "ci/github/nightly.yml").string());
  ASSERT_TRUE(doc["on"]["schedule"].IsSequence());
  EXPECT_NE(text.find("bash ci/nightly.sh"), std::string::npos);
  EXPECT_NE(text.find("actions/upload-artifact"), std::string::npos);
  EXPECT_NE(text.find("actions/cache"), std::string::npos);
  // The artifact directory is the one nightly.sh is told to write.
  EXPECT_EQ(doc["jobs"]["nightly"]["env"]["NIGHTLY_OUT"].as<std::string>(), "runs/nightly");
  bool uploaded = false;
  for (const auto& step : doc["jobs"]["nightly"]["steps"]) {
    if (step["uses"] && step["uses"].as<std::string>().rfind("actions/upload-artifact", 0) == 0) {
      uploaded = step["with"]["path"].as<std::string>() == "runs/nightly";
    }
  }
  EXPECT_TRUE(uploaded) << "runs/nightly is kept as an artifact";
}

TEST(CiTemplates, GitlabHasATestJobAndAScheduledNightlyJob) {
  const std::string text = check_template("ci/gitlab-ci.yml");
  const YAML::Node doc = YAML::LoadFile((kSource / "ci/gitlab-ci.yml").string());
  std::set<std::string> stages;
  for (const auto& s : doc["stages"]) stages.insert(s.as<std::string>());
  int jobs = 0;
  for (const auto& kv : doc) {
    const YAML::Node& job = kv.second;
    if (!job.IsMap() || !job["script"]) continue;
    ++jobs;
    EXPECT_TRUE(stages.count(job["stage"].as<std::string>())) << kv.first.as<std::string>() << ": unknown stage";
  }
  EXPECT_EQ(jobs, 2);
  EXPECT_NE(text.find("--replay-only --junit"), std::string::npos);
  EXPECT_NE(text.find("bash ci/nightly.sh"), std::string::npos);
  EXPECT_TRUE(doc["nightly"]["artifacts"]["reports"]["junit"].IsSequence());
  EXPECT_TRUE(doc["cache"]["paths"].IsSequence()) << "keeps a build cache";
}

TEST(CiTemplates, NightlyShWritesTheJunitFilesAndSummaryTheTemplatesKeep) {
  const std::string nightly = read_all(kSource / "ci/nightly.sh");
  for (const auto& p : repo_paths(nightly)) expect_exists(p, "ci/nightly.sh");
  for (const auto& inv : invocations(nightly)) expect_accepted(inv, "ci/nightly.sh");
  // runs/nightly/<file> in the GitLab template ↔ "$out/<file>" in nightly.sh.
  const YAML::Node doc = YAML::LoadFile((kSource / "ci/gitlab-ci.yml").string());
  for (const auto& f : doc["nightly"]["artifacts"]["reports"]["junit"]) {
    const std::string name = fs::path(f.as<std::string>()).filename().string();
    EXPECT_NE(nightly.find("\"$out/" + name + "\""), std::string::npos) << "nightly.sh does not write " << name;
  }
  EXPECT_NE(nightly.find("GITHUB_STEP_SUMMARY"), std::string::npos);
  // Options handed on through ci/regression.sh are `safeprio regress` options.
  std::smatch m;
  const std::string joined = std::regex_replace(nightly, std::regex(R"(\\\n)"), " ");
  ASSERT_TRUE(std::regex_search(joined, m, std::regex(R"(bash ci/regression\.sh([^\n]*))")));
  Invocation regress{"regress", {}};
  std::istringstream words(m[1].str());
  std::string w;
  while (words >> w) {
    if (w.rfind("--", 0) == 0) regress.options.push_back(w);
  }
  EXPECT_FALSE(regress.options.empty());
  expect_accepted(regress, "ci/nightly.sh → ci/regression.sh");
}

}  // namespace
}  // namespace safeprio::cli
