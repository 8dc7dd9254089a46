// Small text helpers shared by every layer above (the engine's run files,
// reports, benchmarks): a number spelled for people and CSV files, and a
// whole text file written in one go.
#pragma once

#include <filesystem>
#include <string>

namespace safeprio::optimize {

/// `value` with `precision` significant digits (std::ostream's default
/// notation); NaN is always spelled "nan" (never "-nan").
std::string format_number(double value, int precision);

/// A table cell: format_number, except that a value that is not finite (a
/// metric of a run without a feasible point) reads "n/a".
std::string format_cell(double value, int precision);

/// Replaces `path` with `text` atomically (write_file_atomic in
/// file_output.hpp); throws WriteError naming the file and the reason.
void write_text(const std::filesystem::path& path, const std::string& text);

}  // namespace safeprio::optimize
