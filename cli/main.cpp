// Thin entry point: builds the CLI11 app from the subcommand table, parses,
// runs the chosen subcommand and maps failures to exit codes.
#include "command.hpp"
#include "options.hpp"
#include "safeprio/engine/batch/batch_evaluator.hpp"
#include "safeprio/optimize/file_output.hpp"
#include "safeprio/version.hpp"

#include <algorithm>
#include <exception>
#include <new>
#include <iostream>

namespace safeprio::cli {
int capped_threads(int requested) {
  const int most = engine::max_thread_count();
  if (requested <= most) return requested;
  std::cerr << "safeprio: note: --threads " << requested << " capped to " << most
            << " (4 per hardware thread; results do not depend on it)\n";
  return most;
}

std::vector<Command>& command_table() {
  static std::vector<Command> table;
  return table;
}
}  // namespace safeprio::cli

int main(int argc, char** argv) {
  using namespace safeprio::cli;
  CLI::App app{"safeprio - learn safe soft task priorities for multi-task torque controllers"};
  app.set_version_flag("--version", std::string("safeprio ") + safeprio::kVersion);
  app.require_subcommand(1);
  // Set before the subcommands are added: they copy it.
  app.failure_message(plain_failure_message);

  auto& table = command_table();
  std::sort(table.begin(), table.end(),
            [](const Command& a, const Command& b) { return a.name < b.name; });
  std::vector<std::string> names;
  for (const auto& command : table) names.push_back(command.name);
  if (const std::string unknown = unknown_subcommand_message(argc, argv, names); !unknown.empty()) {
    std::cerr << "safeprio: error: " << unknown << "\nRun 'safeprio --help' for the usage.\n";
    return kBadInput;
  }
  RunFunction chosen;
  for (auto& command : table) {
    CLI::App* sub = app.add_subcommand(command.name, command.description);
    auto run = std::make_shared<RunFunction>(command.setup(*sub));
    sub->final_callback([run, &chosen] { chosen = *run; });
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kSuccess : kBadInput;
  }
  try {
    return chosen ? chosen() : kBadInput;
  } catch (const safeprio::optimize::WriteError& e) {
    // The files written before are intact (optimize/file_output.hpp).
    std::cerr << "safeprio: error: " << e.what() << '\n';
    return kWriteFailed;
  } catch (const std::bad_alloc&) {
    // Every reader bounds what it allocates (sizes, counts, YAML nodes); this
    // is the last resort, worded for the user rather than the allocator.
    std::cerr << "safeprio: error: out of memory: the input asks for more memory than this machine can give "
                 "(a file that expands far beyond its size, or a size or count set too high)\n";
    return kBadInput;
  } catch (const std::exception& e) {
    std::cerr << "safeprio: error: " << e.what() << '\n';
    return kBadInput;
  }
}
