#include "safeprio/reports/junit.hpp"

#include "data/markup.hpp"

#include <fstream>
#include <iomanip>
#include <sstream>

namespace safeprio::reports {
namespace {

std::string seconds(double s) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << (s > 0.0 ? s : 0.0);
  return out.str();
}

}  // namespace

std::string junit_xml(const std::vector<JunitSuite>& suites) {
  long tests = 0, failures = 0;
  double time = 0.0;
  for (const auto& suite : suites) {
    for (const auto& c : suite.cases) {
      ++tests;
      failures += c.failed ? 1 : 0;
      time += c.time_s > 0.0 ? c.time_s : 0.0;
    }
  }
  std::ostringstream xml;
  xml << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<testsuites name=\"safeprio\" tests=\"" << tests << "\" failures=\"" << failures << "\" errors=\"0\" time=\""
      << seconds(time) << "\">\n";
  for (const auto& suite : suites) {
    long suite_failures = 0;
    double suite_time = 0.0;
    for (const auto& c : suite.cases) {
      suite_failures += c.failed ? 1 : 0;
      suite_time += c.time_s > 0.0 ? c.time_s : 0.0;
    }
    xml << "  <testsuite name=\"" << markup_escape(suite.name) << "\" tests=\"" << suite.cases.size() << "\" failures=\""
        << suite_failures << "\" errors=\"0\" skipped=\"0\" time=\"" << seconds(suite_time) << "\"";
    if (!suite.timestamp.empty()) xml << " timestamp=\"" << markup_escape(suite.timestamp) << "\"";
    xml << ">\n";
    for (const auto& c : suite.cases) {
      xml << "    <testcase classname=\"" << markup_escape(c.classname) << "\" name=\"" << markup_escape(c.name)
          << "\" time=\"" << seconds(c.time_s) << "\"";
      if (c.failed) {
        xml << ">\n      <failure message=\"" << markup_escape(c.message) << "\" type=\"failure\">"
            << markup_escape(c.details.empty() ? c.message : c.details) << "</failure>\n    </testcase>\n";
      } else if (!c.details.empty()) {
        xml << ">\n      <system-out>" << markup_escape(c.details) << "</system-out>\n    </testcase>\n";
      } else {
        xml << "/>\n";
      }
    }
    xml << "  </testsuite>\n";
  }
  xml << "</testsuites>\n";
  return xml.str();
}

void write_junit(const std::filesystem::path& file, const std::vector<JunitSuite>& suites) {
  std::error_code ec;
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path(), ec);
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error(file.string() + ": cannot open for writing");
  out << junit_xml(suites);
  out.close();
  if (!out) throw std::runtime_error(file.string() + ": write failed");
}

}  // namespace safeprio::reports
