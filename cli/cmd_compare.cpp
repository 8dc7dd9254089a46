// `safeprio compare RUN_A RUN_B [--out DIR]`: two run directories of one
// scenario (or two `regress --out` directories) side by side
// (reports/compare.hpp). Exit 0 when B is not worse than A, 1 when B's φ is
// lower by more than --tolerance or B violates a constraint A does not,
// 2 for bad input.
#include "command.hpp"
#include "options.hpp"

#include "safeprio/reports/compare.hpp"

#include <iostream>
#include <memory>

namespace safeprio::cli {
namespace {

struct CompareCliOptions {
  std::string a, b, out;
  reports::CompareOptions options;
};

RunFunction setup_compare(CLI::App& app) {
  auto o = std::make_shared<CompareCliOptions>();
  app.add_option("RUN_A", o->a, "Run directory (or regress --out directory) A, e.g. before a change")
      ->required()
      ->check(CLI::ExistingDirectory);
  app.add_option("RUN_B", o->b, "Run directory (or regress --out directory) B, e.g. after it")
      ->required()
      ->check(CLI::ExistingDirectory);
  app.add_option("--out", o->out, "Write DIR/compare.md, DIR/compare.html and the overlay figures");
  app.add_option("--tolerance", o->options.fitness_tolerance,
                 "B is worse when its best fitness is below A's minus this (φ is maximized)")
      ->check(finite_number(0.0))
      ->capture_default_str();
  return [o] {
    const reports::Comparison cmp = reports::compare_directories(o->a, o->b, o->options);
    std::cout << reports::comparison_markdown(cmp);
    if (!o->out.empty()) {
      const auto files = reports::write_comparison(cmp, o->out);
      std::cout << "wrote " << files.size() << " files to " << o->out << " (compare.md, compare.html)\n";
    }
    std::cout << "compare: " << (cmp.identical() ? "no difference" : cmp.worse() ? "B is worse" : "B is not worse")
              << "\n";
    return cmp.worse() ? int{kCheckFailed} : int{kSuccess};
  };
}

const CommandRegistrar registrar{
    {"compare", "Compare two runs of one scenario (before/after a change): table, overlay figures, verdict",
     setup_compare}};

}  // namespace
}  // namespace safeprio::cli
