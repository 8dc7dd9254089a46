// `safeprio version`: program and dependency versions, for result provenance.
#include "assets.hpp"
#include "command.hpp"
#include "safeprio/version.hpp"

#include <iostream>

namespace safeprio::cli {
namespace {

RunFunction setup_version(CLI::App&) {
  return [] {
    std::cout << "safeprio " << kVersion << " (" << kBuildType << ", commit " << kCommit << ")\n";
    std::string why;
    const auto data = data_dir(&why);
    std::cout << "data: " << (data.empty() ? "none (" + why + ")" : data.string()) << "\n";
    return int{kSuccess};
  };
}

const CommandRegistrar registrar{{"version", "Print the program version", setup_version}};

}  // namespace
}  // namespace safeprio::cli
