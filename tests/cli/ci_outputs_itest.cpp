// What safeprio hands to CI systems: JUnit files (validated with xmllint
// against assets/schemas/junit.xsd), report.html rendered by a real browser
// (headless Chromium), and `safeprio compare` of two real RB1 runs.
#include "common/command_run.hpp"
#include "engine/scenario_support.hpp"
#include "reports/test_images.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <regex>

namespace safeprio::cli {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using safeprio::test::run_command;
using safeprio::test::run_safeprio;
using reports::testing::read_all;

const fs::path kSource = SAFEPRIO_SOURCE_DIR;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "ci_outputs" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

bool have(const std::string& tool) { return run_command("command -v " + tool + " >/dev/null").exit_code == 0; }

void expect_valid_junit(const fs::path& file) {
  ASSERT_TRUE(have("xmllint")) << "xmllint missing: bash ci/install-deps.sh installs libxml2-utils";
  const auto r = run_command("xmllint --noout --schema " + (kSource / "assets/schemas/junit.xsd").string() + " " + file.string());
  EXPECT_EQ(r.exit_code, 0) << file << " does not validate:\n" << r.output;
}

std::string unescape(std::string s) {
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"&lt;", "<"}, {"&gt;", ">"}, {"&quot;", "\""}, {"&apos;", "'"}, {"&amp;", "&"}}) {
    for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) s.replace(at, from.size(), to);
  }
  return s;
}

struct Case {
  std::string classname, name, failure;  ///< failure: the message, "" when passed
  bool failed = false;
};

std::vector<Case> junit_cases(const std::string& xml) {
  std::vector<Case> cases;
  const std::regex testcase(R"re(<testcase classname="([^"]*)" name="([^"]*)"[^>]*?(/>|>([\s\S]*?)</testcase>))re");
  const std::regex failure(R"re(<failure message="([^"]*)")re");
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), testcase); it != std::sregex_iterator(); ++it) {
    Case c{unescape((*it)[1]), unescape((*it)[2]), {}, false};
    const std::string body = (*it)[4];
    std::smatch m;
    if (std::regex_search(body, m, failure)) {
      c.failed = true;
      c.failure = unescape(m[1]);
    }
    cases.push_back(c);
  }
  return cases;
}

TEST(RegressJunit, OneValidTestCasePerCheckAndATamperedBaselineFailsExactlyThatCheck) {
  const fs::path dir = fresh_dir("regress_junit");
  const auto ok = run_safeprio("regress rb1_start rb2_start --replay-only --junit " + (dir / "ok.xml").string());
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  expect_valid_junit(dir / "ok.xml");
  const auto ok_cases = junit_cases(read_all(dir / "ok.xml"));
  ASSERT_EQ(ok_cases.size(), 2u);
  EXPECT_EQ(ok_cases[0].classname, "rb1_start");
  EXPECT_EQ(ok_cases[0].name, "replay");
  EXPECT_EQ(ok_cases[1].classname, "rb2_start");
  EXPECT_FALSE(ok_cases[0].failed || ok_cases[1].failed);

  // The stored fitness moved by 1e-6: its replay check, and only it, fails.
  nlohmann::json tampered = nlohmann::json::parse(read_all(kSource / "assets/baselines/rb1_start.json"));
  tampered["scenario"] = (kSource / "assets/scenarios/rb1.yaml").string();
  tampered["solution"]["fitness"] = tampered["solution"]["fitness"].get<double>() + 1e-6;
  std::ofstream(dir / "tampered.json") << tampered.dump(2);
  const auto bad = run_safeprio("regress " + (dir / "tampered.json").string() + " rb2_start --replay-only --junit " +
                                (dir / "bad.xml").string());
  ASSERT_EQ(bad.exit_code, 1) << bad.output;
  expect_valid_junit(dir / "bad.xml");
  const std::string xml = read_all(dir / "bad.xml");
  EXPECT_THAT(xml, HasSubstr("tests=\"2\" failures=\"1\""));
  const auto cases = junit_cases(xml);
  ASSERT_EQ(cases.size(), 2u);
  EXPECT_EQ(cases[0].classname, "tampered");
  EXPECT_EQ(cases[0].name, "replay");
  ASSERT_TRUE(cases[0].failed);
  EXPECT_FALSE(cases[1].failed);
  // The failure message is the FAIL line the console printed.
  EXPECT_EQ(cases[0].failure.rfind("FAIL ", 0), 0u) << cases[0].failure;
  EXPECT_THAT(bad.output, HasSubstr(cases[0].failure + "\n"));
}

TEST(BenchJunit, OneTestCasePerProblemAndAlgorithmFailingByTheDocumentedRule) {
  const fs::path dir = fresh_dir("bench_junit");
  const auto r = run_safeprio("bench analytic --problems g06,g09 --algos cmaes-vanilla,slsqp --reps 3 --budget 400 "
                              "--threads 1 --no-report --junit-min-success 0.5 --out " + (dir / "bench").string() +
                              " --junit " + (dir / "bench.xml").string());
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.output;
  expect_valid_junit(dir / "bench.xml");
  const auto cases = junit_cases(read_all(dir / "bench.xml"));
  ASSERT_EQ(cases.size(), 4u);
  // The rule, recomputed from results.json: a case fails when a run ends
  // infeasible (m2 > tau) or fewer than half of its runs succeed.
  const auto results = nlohmann::json::parse(read_all(dir / "bench" / "results.json"));
  const double tau = results["feasibility_tolerance"].get<double>();
  std::map<std::pair<std::string, std::string>, std::pair<int, int>> counts;  // (successes, runs)
  std::map<std::pair<std::string, std::string>, bool> infeasible;
  for (const auto& run : results["runs"]) {
    const auto key = std::make_pair("bench." + run["problem"].get<std::string>(), run["algo"].get<std::string>());
    counts[key].first += run["success"].get<bool>() ? 1 : 0;
    counts[key].second += 1;
    if (run["m2"].is_null() || run["m2"].get<double>() > tau) infeasible[key] = true;
  }
  int failed = 0;
  for (const auto& c : cases) {
    const auto key = std::make_pair(c.classname, c.name);
    ASSERT_TRUE(counts.count(key)) << c.classname << " " << c.name;
    const bool expected = infeasible[key] || counts[key].first < 0.5 * counts[key].second;
    EXPECT_EQ(c.failed, expected) << c.classname << " " << c.name << ": " << c.failure;
    failed += c.failed;
  }
  EXPECT_EQ(r.exit_code, failed > 0 ? 1 : 0) << r.output;
}

// Grey, blurred (so that the comparison does not depend on the image's
// position modulo the reduction) and reduced 4 times.
cv::Mat coarse(const cv::Mat& img) {
  cv::Mat g;
  cv::cvtColor(img, g, cv::COLOR_BGR2GRAY);
  cv::GaussianBlur(g, g, {0, 0}, 3.0);
  cv::resize(g, g, {}, 0.25, 0.25, cv::INTER_AREA);
  return g;
}

// Best normalized correlation of `figure`, scaled to each width in
// [lo, hi], anywhere in the coarse screenshot.
double best_match(const cv::Mat& coarse_shot, const cv::Mat& figure, int lo, int hi) {
  double best = -1;
  for (int w = lo; w <= hi; w += 2) {
    const int h = static_cast<int>(std::lround(static_cast<double>(w) * figure.rows / figure.cols));
    cv::Mat scaled, score;
    cv::resize(figure, scaled, {w, h}, 0, 0, cv::INTER_AREA);
    const cv::Mat t = coarse(scaled);
    if (t.cols > coarse_shot.cols || t.rows > coarse_shot.rows) continue;
    cv::matchTemplate(coarse_shot, t, score, cv::TM_CCOEFF_NORMED);
    double mx = 0;
    cv::minMaxLoc(score, nullptr, &mx);
    best = std::max(best, mx);
  }
  return best;
}

// Headless Chromium's screenshot of `page` in a 1500 px wide window.
safeprio::test::CommandRun screenshot(const fs::path& page, const fs::path& png, int height) {
  const std::string dir = page.parent_path().string();
  return run_command("cd " + dir + " && HOME=" + dir + " chromium --headless --no-sandbox --disable-gpu --hide-scrollbars " +
                     "--window-size=1500," + std::to_string(height) + " --screenshot=" + png.string() + " file://" +
                     page.string());
}

TEST(ReportHtml, HeadlessChromiumShowsEveryFigureOfARealRun) {
  ASSERT_TRUE(have("chromium")) << "chromium missing: bash ci/install-deps.sh installs it";
  const fs::path dir = fresh_dir("html_rb1");
  const auto run = run_safeprio("optimize rb1 --budget 12 --threads 1 --quiet --out " + (dir / "run").string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const fs::path html = dir / "run" / "report.html";
  ASSERT_TRUE(fs::exists(html));
  // The page alone, away from its PNGs: everything it shows is inside it.
  fs::copy_file(html, dir / "alone.html");
  const fs::path shot = dir / "screenshot.png";
  const auto chrome = screenshot(dir / "alone.html", shot, 14000);
  ASSERT_EQ(chrome.exit_code, 0) << chrome.output;
  const cv::Mat page = reports::testing::load(shot);
  ASSERT_FALSE(page.empty()) << chrome.output;
  ASSERT_EQ(page.cols, 1500);
  // Each figure shown at its own width, or scaled into the page's 1400 px column.
  const cv::Mat coarse_page = coarse(page);
  for (const char* f : {"convergence.png", "priorities.png", "torques.png", "joints.png", "errors_distances.png",
                        "paths.png", "filmstrip.png", "cmaes.png", "summary.png"}) {
    const cv::Mat figure = reports::testing::load(dir / "run" / f);
    ASSERT_FALSE(figure.empty()) << f;
    const int shown = std::min(figure.cols, 1400);
    const double match = best_match(coarse_page, figure, shown - 4, shown + 4);
    EXPECT_GT(match, 0.95) << f << " is not visible in " << shot;
    std::cout << "report.html in Chromium: " << f << " found with correlation " << match << "\n";
  }
  // Control: the same page with its images broken must not pass the same check.
  std::string broken = read_all(dir / "alone.html");
  for (std::size_t at = broken.find("base64,"); at != std::string::npos; at = broken.find("base64,", at + 8)) {
    broken.replace(at, 7, "base64,!");
  }
  std::ofstream(dir / "broken.html") << broken;
  const fs::path broken_shot = dir / "broken.png";
  const auto chrome2 = screenshot(dir / "broken.html", broken_shot, 4000);
  ASSERT_EQ(chrome2.exit_code, 0) << chrome2.output;
  const cv::Mat convergence = reports::testing::load(dir / "run" / "convergence.png");
  EXPECT_LT(best_match(coarse(reports::testing::load(broken_shot)), convergence, convergence.cols - 4, convergence.cols + 4), 0.8);
}

TEST(Compare, TwoRealRb1RunsOfDifferentSeedsAndARunWithItself) {
  const fs::path dir = fresh_dir("compare_rb1");
  for (const char* seed : {"1", "2"}) {
    const auto r = run_safeprio(std::string("optimize rb1 --budget 60 --threads 1 --quiet --no-report --seed ") + seed +
                                " --out " + (dir / (std::string("seed") + seed)).string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  const auto a = nlohmann::json::parse(read_all(dir / "seed1" / "result.json"));
  const auto b = nlohmann::json::parse(read_all(dir / "seed2" / "result.json"));
  const auto cmp = run_safeprio("compare " + (dir / "seed1").string() + " " + (dir / "seed2").string() + " --out " +
                                (dir / "out").string());
  // Worse: φ below A's by more than the default tolerance 1e-6, a constraint newly violated,
  bool newly_violated = false;
  for (std::size_t i = 0; i < a["constraints"].size(); ++i) {
    newly_violated = newly_violated || (b["constraints"][i].get<double>() > 0 && !(a["constraints"][i].get<double>() > 0));
  }
  // or B's best touches an obstacle with its geometry and A's does not (audit.json).
  const bool newly_touching = nlohmann::json::parse(read_all(dir / "seed2" / "audit.json"))["touching"] == 1 &&
                              nlohmann::json::parse(read_all(dir / "seed1" / "audit.json"))["touching"] == 0;
  const bool worse =
      b["best_fitness"].get<double>() < a["best_fitness"].get<double>() - 1e-6 || newly_violated || newly_touching;
  EXPECT_EQ(cmp.exit_code, worse ? 1 : 0) << cmp.output;
  EXPECT_THAT(cmp.output, HasSubstr("| best fitness φ |"));
  EXPECT_THAT(cmp.output, HasSubstr("| evaluations | " + std::to_string(a["evaluations"].get<long>()) + " | " +
                                    std::to_string(b["evaluations"].get<long>()) + " |"));
  EXPECT_THAT(cmp.output, HasSubstr("| dist_"));
  for (const char* f : {"compare_convergence.png", "compare_priorities.png", "compare_torques.png", "compare_errors.png",
                        "compare_distances.png", "compare_paths.png"}) {
    const cv::Mat img = reports::testing::load(dir / "out" / f);
    ASSERT_FALSE(img.empty()) << f;
    EXPECT_GT(reports::testing::ink_fraction(img), 0.01) << f;
    // A in blue (0, 114, 178) and B in orange (230, 159, 0), both drawn.
    EXPECT_GT(reports::testing::count_color(img, {0, 114, 178}, 30), 50) << f << ": no A curve";
    EXPECT_GT(reports::testing::count_color(img, {230, 159, 0}, 30), 50) << f << ": no B curve";
  }
  EXPECT_TRUE(fs::exists(dir / "out" / "compare.md"));
  EXPECT_THAT(read_all(dir / "out" / "compare.html"), HasSubstr("data:image/png;base64,"));

  const auto same = run_safeprio("compare " + (dir / "seed1").string() + " " + (dir / "seed1").string());
  EXPECT_EQ(same.exit_code, 0) << same.output;
  EXPECT_THAT(same.output, HasSubstr("compare: no difference"));
  EXPECT_THAT(same.output, HasSubstr("| best fitness φ | " ));
}

TEST(Compare, ABestWhoseGeometryNewlyTouchesIsWorseEvenWithABetterFitness) {
  // A: E1 from its own start (only the posture task on: the arms stay clear
  // of the wall); B: E1 from the stored E1 best, whose right hand ends inside
  // the wall although no constraint of the scenario is violated. B's φ is
  // higher; the audit alone makes it worse.
  const fs::path dir = fresh_dir("compare_touching");
  const fs::path touching =
      engine::testing::write_scenario_file(dir / "icub_e1_touching.yaml", engine::testing::icub_e1_touching_start());
  for (const auto& [name, scenario] : {std::pair<std::string, std::string>{"a", "icub_e1"}, {"b", touching.string()}}) {
    const auto r = run_safeprio("optimize " + scenario + " --budget 1 --reps 1 --threads 1 --quiet --no-report --out " +
                                (dir / name).string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  const auto a = nlohmann::json::parse(read_all(dir / "a" / "audit.json"));
  const auto b = nlohmann::json::parse(read_all(dir / "b" / "audit.json"));
  ASSERT_EQ(a["touching"], 0);
  ASSERT_EQ(b["touching"], 1);
  const auto cmp = run_safeprio("compare " + (dir / "a").string() + " " + (dir / "b").string());
  EXPECT_EQ(cmp.exit_code, 1) << cmp.output;
  EXPECT_THAT(cmp.output, HasSubstr("B's best touches an obstacle with its geometry and A's does not"));
  EXPECT_THAT(cmp.output, HasSubstr("| whole geometry of the best (audit.json) | clear: geometry clear"));
  EXPECT_THAT(cmp.output, HasSubstr("| **touches**: GEOMETRY TOUCHES: closest r_hand to wall"));
  EXPECT_THAT(cmp.output, Not(HasSubstr("best fitness φ -")));  // B's φ is not the reason
  // The other way round the audit is no reason (A touches, B is clear), but B's φ is lower.
  const auto back = run_safeprio("compare " + (dir / "b").string() + " " + (dir / "a").string());
  EXPECT_EQ(back.exit_code, 1) << back.output;
  EXPECT_THAT(back.output, Not(HasSubstr("geometry and A's does not")));
  // Without audit.json (optimize --no-audit, older runs): said so, no verdict from it.
  fs::remove(dir / "b" / "audit.json");
  const auto unaudited = run_safeprio("compare " + (dir / "a").string() + " " + (dir / "b").string());
  EXPECT_EQ(unaudited.exit_code, 0) << unaudited.output;
  EXPECT_THAT(unaudited.output, HasSubstr("| not audited |"));
}

TEST(Compare, RegressDirectoriesAndBadInput) {
  const fs::path dir = fresh_dir("compare_regress");
  for (const char* name : {"r1", "r2"}) {
    const auto r = run_safeprio("regress rb1_start --replay-only --out " + (dir / name).string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  const auto same = run_safeprio("compare " + (dir / "r1").string() + " " + (dir / "r2").string());
  EXPECT_EQ(same.exit_code, 0) << same.output;
  EXPECT_THAT(same.output, HasSubstr("| rb1_start | replay |"));
  EXPECT_THAT(same.output, HasSubstr("compare: no difference"));
  // A stored regression result worse in B: exit 1.
  auto json = nlohmann::json::parse(read_all(dir / "r2" / "regression.json"));
  json["baselines"][0]["checks"][0]["fitness"] = json["baselines"][0]["checks"][0]["fitness"].get<double>() - 0.01;
  std::ofstream(dir / "r2" / "regression.json") << json.dump(2);
  const auto worse = run_safeprio("compare " + (dir / "r1").string() + " " + (dir / "r2").string());
  EXPECT_EQ(worse.exit_code, 1) << worse.output;
  EXPECT_THAT(worse.output, HasSubstr("**B worse**"));
  // A regress directory against an empty one: bad input naming it.
  fs::create_directories(dir / "empty");
  const auto bad = run_safeprio("compare " + (dir / "r1").string() + " " + (dir / "empty").string());
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_THAT(bad.output, HasSubstr("empty: no regression.json"));
}

}  // namespace
}  // namespace safeprio::cli
