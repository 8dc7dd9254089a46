// `safeprio report DIR`: (re)generates every figure of a run or benchmark
// directory and DIR/report.md (see reports/report.hpp).
#include "command.hpp"

#include "safeprio/engine/model/urdf_loader.hpp"
#include "safeprio/reports/report.hpp"

#include <iostream>
#include <memory>
#include <string>
#include <vector>

namespace safeprio::cli {
namespace {

struct ReportOptions {
  std::string dir;
  bool quiet = false;
  std::vector<std::string> packages;
};

RunFunction setup_report(CLI::App& sub) {
  auto opts = std::make_shared<ReportOptions>();
  sub.add_option("DIR", opts->dir, "Run directory (safeprio optimize) or benchmark directory (safeprio bench)")
      ->required()
      ->check(CLI::ExistingDirectory);
  sub.add_flag("--quiet", opts->quiet, "Do not list the files written");
  sub.add_option("--package", opts->packages,
                 "Resolve package://NAME/ to DIR for the robot's meshes (NAME=DIR, repeatable; after config.yaml's "
                 "robot.packages, before the environment)");
  return [opts] {
    const auto kind = reports::detect_directory(opts->dir);
    reports::ReportOptions options;
    for (const auto& package : opts->packages) options.packages.insert(engine::parse_package_option(package));
    const auto files = reports::write_report(opts->dir, options);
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
