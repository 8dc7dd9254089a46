// The small text and JSON helpers every layer above shares.
#include "safeprio/optimize/json_number.hpp"
#include "safeprio/optimize/text.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace safeprio::optimize {
namespace {

namespace fs = std::filesystem;

TEST(FormatNumber, SeventeenDigitsReadBackExactly) {
  for (double x : {0.1, -0.26238018644471461, 2.8000000000000003, 1e-300, 123456789.0}) {
    const std::string text = format_number(x, 17);
    EXPECT_EQ(std::stod(text), x) << text;
  }
  EXPECT_EQ(format_number(0.1, 17), "0.10000000000000001");
  EXPECT_EQ(format_number(1.0, 17), "1");
}

TEST(FormatNumber, PrecisionIsSignificantDigits) {
  EXPECT_EQ(format_number(3.14159265, 3), "3.14");
  EXPECT_EQ(format_number(0.000123456, 2), "0.00012");
  EXPECT_EQ(format_number(1234567.0, 3), "1.23e+06");
}

TEST(FormatNumber, NanIsAlwaysNanAndInfinitiesKeepTheirSign) {
  EXPECT_EQ(format_number(std::numeric_limits<double>::quiet_NaN(), 17), "nan");
  EXPECT_EQ(format_number(-std::numeric_limits<double>::quiet_NaN(), 10), "nan");
  EXPECT_EQ(format_number(std::numeric_limits<double>::infinity(), 6), "inf");
  EXPECT_EQ(format_number(-std::numeric_limits<double>::infinity(), 6), "-inf");
}

TEST(NumberOrNull, NonFiniteValuesBecomeNull) {
  EXPECT_EQ(number_or_null(1.5).dump(), "1.5");
  EXPECT_TRUE(number_or_null(std::numeric_limits<double>::quiet_NaN()).is_null());
  EXPECT_TRUE(number_or_null(-std::numeric_limits<double>::infinity()).is_null());
  Eigen::VectorXd v(3);
  v << 0.25, std::numeric_limits<double>::infinity(), -2.0;
  EXPECT_EQ(numbers_or_null(v).dump(), "[0.25,null,-2.0]");
  EXPECT_EQ(numbers_or_null(Eigen::VectorXd()).dump(), "[]");
}

TEST(WriteText, ReplacesTheFileWithTheTextByteForByte) {
  const fs::path dir = fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "write_text";
  fs::create_directories(dir);
  const fs::path file = dir / "a.txt";
  write_text(file, "a much longer first version\n");
  const std::string text("line 1\r\nline 2\n\0tail", 20);
  write_text(file, text);
  std::ifstream in(file, std::ios::binary);
  std::stringstream read;
  read << in.rdbuf();
  EXPECT_EQ(read.str(), text);
}

TEST(WriteText, AFileThatCannotBeWrittenIsNamed) {
  const fs::path file = fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "no-such-dir" / "x" / "a.txt";
  try {
    write_text(file, "x");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    // Written through FILE.tmp and a rename (file_output.hpp), so the temporary is named.
    EXPECT_EQ(std::string(e.what()), file.string() + ".tmp: cannot open for writing: No such file or directory");
  }
}

}  // namespace
}  // namespace safeprio::optimize
