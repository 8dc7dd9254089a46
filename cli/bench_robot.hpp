// `safeprio bench robot` (cmd_bench_robot.cpp), a subcommand of `bench` (cmd_bench.cpp).
#pragma once

#include "command.hpp"

namespace safeprio::cli {

/// Declares `robot` on the `bench` subcommand and returns its action.
RunFunction setup_bench_robot(CLI::App& bench);

}  // namespace safeprio::cli
