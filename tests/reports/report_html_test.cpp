// report.html and the JUnit writer: the HTML page embeds the very bytes of
// each image, the JUnit text escapes what XML forbids and counts right.
#include "safeprio/reports/junit.hpp"
#include "safeprio/reports/report.hpp"

#include "reports/synthetic_dirs.hpp"
#include "reports/test_images.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <regex>

namespace safeprio::reports {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

// The RFC 4648 §10 test vectors.
TEST(Base64, MatchesTheRfcTestVectors) {
  EXPECT_EQ(base64_encode(""), "");
  EXPECT_EQ(base64_encode("f"), "Zg==");
  EXPECT_EQ(base64_encode("fo"), "Zm8=");
  EXPECT_EQ(base64_encode("foo"), "Zm9v");
  EXPECT_EQ(base64_encode("foob"), "Zm9vYg==");
  EXPECT_EQ(base64_encode("fooba"), "Zm9vYmE=");
  EXPECT_EQ(base64_encode("foobar"), "Zm9vYmFy");
  EXPECT_EQ(base64_encode(std::string("\xff\xfe\x00", 3)), "//4A");
}

TEST(ReportHtml, EmbedsEveryImageOfTheRunReportAndItsTables) {
  const fs::path dir = fs::path(SAFEPRIO_BINARY_DIR) / "test_output" / "reports" / "html_run";
  fs::remove_all(dir);
  fs::create_directories(dir);
  testing::write_run_dir(dir);
  const auto files = write_report(dir);
  ASSERT_EQ(files.back().filename(), "report.html");
  const std::string html = testing::read_all(dir / "report.html");
  EXPECT_THAT(html, HasSubstr("<!DOCTYPE html>"));
  EXPECT_THAT(html, HasSubstr("<td>best fitness φ</td><td>-0.4</td>"));
  // Self-contained: no image is referenced by file name, each PNG's exact bytes are inside.
  EXPECT_THAT(html, Not(HasSubstr("src=\"convergence.png\"")));
  int embedded = 0;
  for (const auto& f : files) {
    if (f.extension() != ".png") continue;
    EXPECT_THAT(html, HasSubstr("data:image/png;base64," + base64_encode(testing::read_all(f)) + "\"")) << f;
    ++embedded;
  }
  EXPECT_EQ(embedded, 9);
  // The animation is embedded too, with its own media type.
  int animations = 0;
  for (const auto& f : files) {
    if (f.extension() != ".webp") continue;
    EXPECT_THAT(html, HasSubstr("data:image/webp;base64," + base64_encode(testing::read_all(f)) + "\"")) << f;
    ++animations;
  }
  const std::regex img("<img ");
  EXPECT_EQ(std::distance(std::sregex_iterator(html.begin(), html.end(), img), std::sregex_iterator()),
            embedded + animations);
}

TEST(ReportHtml, EscapesTextAndSaysWhenAnImageIsMissing) {
  const std::string html = report_html("# a <b> & c\n\n![gone.png](gone.png)\n\n| x | a \\| b |\n|---|---|\n| 1 | `2` |\n",
                                       fs::path(SAFEPRIO_BINARY_DIR) / "no_such_dir");
  EXPECT_THAT(html, HasSubstr("<h1>a &lt;b&gt; &amp; c</h1>"));
  EXPECT_THAT(html, HasSubstr("<strong>Missing image:</strong> gone.png"));
  EXPECT_THAT(html, HasSubstr("<th>a | b</th>"));
  EXPECT_THAT(html, HasSubstr("<td><code>2</code></td>"));
}

TEST(Junit, CountsCasesAndEscapesMessages) {
  JunitSuite suite{"s", "2026-12-13T04:30:00Z", {}};
  suite.cases.push_back({"rb1", "replay", 1.5, false, "", "PASS fine"});
  suite.cases.push_back({"rb1", "optimization", 2.25, true, "FAIL φ < \"x\" & 'y'", ""});
  suite.cases.push_back({"rb2", "replay", 0.0, false, "", ""});
  const std::string xml = junit_xml({suite});
  EXPECT_THAT(xml, HasSubstr("<testsuites name=\"safeprio\" tests=\"3\" failures=\"1\" errors=\"0\" time=\"3.750\">"));
  EXPECT_THAT(xml, HasSubstr("<testsuite name=\"s\" tests=\"3\" failures=\"1\" errors=\"0\" skipped=\"0\" time=\"3.750\" "
                             "timestamp=\"2026-12-13T04:30:00Z\">"));
  EXPECT_THAT(xml, HasSubstr("<failure message=\"FAIL φ &lt; &quot;x&quot; &amp; &apos;y&apos;\" type=\"failure\">"));
  EXPECT_THAT(xml, HasSubstr("<system-out>PASS fine</system-out>"));
  EXPECT_THAT(xml, HasSubstr("<testcase classname=\"rb2\" name=\"replay\" time=\"0.000\"/>"));
  EXPECT_THAT(junit_xml({JunitSuite{"t", "", {{"a", "b\x01", 0.0, false, "", ""}}}}), HasSubstr("name=\"b \""));
}

}  // namespace
}  // namespace safeprio::reports
