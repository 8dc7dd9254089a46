// Option checks and parse-failure messages in plain words, shared by the
// subcommands: "--budget must be a positive integer, got 'abc'" instead of
// CLI11's "Value abc not in range 2.2e-308 to 1797...(300 digits)", seeds
// without the wrap of "-1" to 2^64 - 1, and "did you mean 'optimize'?" for a
// misspelled subcommand.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace safeprio::cli {

/// A whole number in [lowest, highest], spelled in decimal digits (a sign
/// only for a negative `lowest`). The message says "a positive integer" for
/// lowest 1, "a non-negative integer" for 0, and gives the upper limit when
/// the value is larger, e.g. "--reps must be an integer at most 2147483647,
/// got '1e12'".
CLI::Validator integer_in(long long lowest, long long highest = std::numeric_limits<long long>::max());
CLI::Validator positive_integer(long long highest = std::numeric_limits<long long>::max());
CLI::Validator non_negative_integer(long long highest = std::numeric_limits<long long>::max());

/// A seed: a whole number in [0, 2^64 - 1] without sign ("-1" is refused,
/// not wrapped around).
CLI::Validator seed_value();

/// A finite number in [lowest, highest] (`open_low`: lowest excluded), e.g.
/// "--exploration must be a number > 0, got '1e999'". NaN and infinities are
/// refused.
CLI::Validator finite_number(double lowest = -std::numeric_limits<double>::max(),
                             double highest = std::numeric_limits<double>::max(), bool open_low = false);

/// CLI11's failure message reworded: "safeprio: error: OPTION must be ...",
/// then where to find the usage.
std::string plain_failure_message(const CLI::App* app, const CLI::Error& error);

/// When argv's first argument that is not an option names no subcommand:
/// "unknown subcommand 'optimise' (did you mean 'optimize'?); subcommands:
/// ...". Empty when it names one (or there is none).
std::string unknown_subcommand_message(int argc, const char* const* argv, const std::vector<std::string>& names);

}  // namespace safeprio::cli
