// `safeprio report DIR`: (re)generates every figure of a run or benchmark
// directory and DIR/report.md (see reports/report.hpp).
#include "command.hpp"

#include "safeprio/reports/report.hpp"

#include <iostream>
#include <memory>
#include <string>

namespace safeprio::cli {
namespace {

struct ReportOptions {
  std::string dir;
  bool quiet = false;
};

RunFunction setup_report(CLI::App& sub) {
  auto opts = std::make_shared<ReportOptions>();
  sub.add_option("DIR", opts->dir, "Run directory (safeprio optimize) or benchmark directory (safeprio bench)")
      ->required()
      ->check(CLI::ExistingDirectory);
  sub.add_flag("--quiet", opts->quiet, "Do not list the files written");
  return [opts] {
    const auto kind = reports::detect_directory(opts->dir);
    const auto files = reports::write_report(opts->dir);
    if (!opts->quiet) {
      std::cout << (kind == reports::DirectoryKind::kBenchmark ? "benchmark" : "run") << " report: " << files.size()
                << " files\n";
      for (const auto& f : files) std::cout << "  " << f.string() << "\n";
    }
    return int{kSuccess};
  };
}

const CommandRegistrar registrar{{"report", "Render the PNG figures and report.md of a run or benchmark directory",
                                  setup_report}};

}  // namespace
}  // namespace safeprio::cli
