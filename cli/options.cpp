#include "options.hpp"

#include "safeprio/engine/scenario/scenario.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <regex>
#include <sstream>

namespace safeprio::cli {
namespace {

// A value as the user typed it, cut so that a 300-digit argument does not
// become a 300-digit message.
std::string quote_value(const std::string& text) {
  constexpr std::size_t kMost = 40;
  return "'" + (text.size() <= kMost ? text : text.substr(0, kMost) + "...") + "'";
}

std::string integer_kind(long long lowest, long long highest) {
  constexpr long long kMost = std::numeric_limits<long long>::max();
  std::string kind = lowest == 1   ? "a positive integer"
                     : lowest == 0 ? "a non-negative integer"
                                   : "an integer >= " + std::to_string(lowest);
  if (highest < kMost) kind += " at most " + std::to_string(highest);
  return kind;
}

bool all_digits(const std::string& text, std::size_t from) {
  if (from >= text.size()) return false;
  for (std::size_t i = from; i < text.size(); ++i)
    if (text[i] < '0' || text[i] > '9') return false;
  return true;
}

}  // namespace

CLI::Validator integer_in(long long lowest, long long highest) {
  const std::string kind = integer_kind(lowest, highest);
  return CLI::Validator(
      [lowest, highest, kind](std::string& text) -> std::string {
        const bool negative = !text.empty() && text[0] == '-';
        const bool signed_ok = negative || (!text.empty() && text[0] == '+');
        if (!all_digits(text, signed_ok ? 1 : 0)) return "must be " + kind + ", got " + quote_value(text);
        errno = 0;
        char* end = nullptr;
        const long long value = std::strtoll(text.c_str(), &end, 10);
        if (errno == ERANGE || value > highest)
          return "must be " + kind + ", got " + quote_value(text) + (negative ? "" : " (too large)");
        if (value < lowest) return "must be " + kind + ", got " + quote_value(text);
        return {};
      },
      kind.substr(kind.find(' ') + 1), "");
}

CLI::Validator positive_integer(long long highest) { return integer_in(1, highest); }
CLI::Validator non_negative_integer(long long highest) { return integer_in(0, highest); }

CLI::Validator seed_value() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const std::string kind = "an integer from 0 to 18446744073709551615";
        if (!all_digits(text, !text.empty() && text[0] == '+' ? 1 : 0)) return "must be " + kind + ", got " + quote_value(text);
        errno = 0;
        char* end = nullptr;
        std::strtoull(text.c_str(), &end, 10);
        if (errno == ERANGE) return "must be " + kind + ", got " + quote_value(text);
        return {};
      },
      "integer in [0, 2^64-1]", "");
}

CLI::Validator finite_number(double lowest, double highest, bool open_low) {
  const bool has_low = lowest > -std::numeric_limits<double>::max();
  const bool has_high = highest < std::numeric_limits<double>::max();
  auto spell = [](double x) {
    std::ostringstream out;
    out << x;
    return out.str();
  };
  std::string kind = "a finite number";
  if (has_low && has_high && !open_low) kind = "a number in [" + spell(lowest) + ", " + spell(highest) + "]";
  else if (has_low && has_high) kind = "a number in (" + spell(lowest) + ", " + spell(highest) + "]";
  else if (has_low) kind = std::string("a number ") + (open_low ? "> " : ">= ") + spell(lowest);
  else if (has_high) kind = "a number <= " + spell(highest);
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        errno = 0;
        char* end = nullptr;
        const double value = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size()) return "must be " + kind + ", got " + quote_value(text);
        if (errno == ERANGE && std::abs(value) > 1.0) return "must be " + kind + ", got " + quote_value(text) + " (too large)";
        if (!std::isfinite(value) || value < lowest || value > highest || (open_low && value == lowest))
          return "must be " + kind + ", got " + quote_value(text);
        return {};
      },
      kind.substr(kind.find(' ') + 1), "");
}

std::string plain_failure_message(const CLI::App* app, const CLI::Error& error) {
  std::string what = error.what();
  // ValidationError spells "NAME: MESSAGE"; ours read "NAME must ...".
  static const std::regex named("^(-{0,2}[A-Za-z0-9_.-]+): must ");
  what = std::regex_replace(what, named, "$1 must ", std::regex_constants::format_first_only);
  std::string out = "safeprio: error: " + what + "\n";
  std::string command = "safeprio";
  for (const CLI::App* sub = app; sub != nullptr && !sub->get_subcommands().empty();) {
    sub = sub->get_subcommands().front();
    command += " " + sub->get_name();
  }
  out += "Run '" + command + " --help' for the options.\n";
  return out;
}

std::string unknown_subcommand_message(int argc, const char* const* argv, const std::vector<std::string>& names) {
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (!word.empty() && word[0] == '-') continue;
    for (const auto& name : names)
      if (name == word) return {};
    std::string best;
    int best_distance = std::numeric_limits<int>::max();
    for (const auto& name : names) {
      const int d = engine::edit_distance(word, name);
      if (d < best_distance) best_distance = d, best = name;
    }
    std::string message = "unknown subcommand " + quote_value(word);
    if (!best.empty() && best_distance <= std::max<int>(2, static_cast<int>(word.size()) / 3))
      message += " (did you mean '" + best + "'?)";
    std::string all;
    for (const auto& name : names) all += (all.empty() ? "" : ", ") + name;
    return message + "; subcommands: " + all;
  }
  return {};
}

}  // namespace safeprio::cli
