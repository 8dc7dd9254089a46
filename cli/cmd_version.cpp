// `safeprio version`: program and dependency versions, for result provenance.
#include "command.hpp"
#include "safeprio/version.hpp"

#include <iostream>

namespace safeprio::cli {
namespace {

RunFunction setup_version(CLI::App&) {
  return [] {
    std::cout << "safeprio " << kVersion << " (" << kBuildType << ", commit " << kCommit << ")\n";
    return int{kSuccess};
  };
}

const CommandRegistrar registrar{{"version", "Print the program version", setup_version}};

}  // namespace
}  // namespace safeprio::cli
