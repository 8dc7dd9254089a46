#include "safeprio/reports/csv.hpp"

#include <gtest/gtest.h>
#include <gmock/gmock.h>

#include <cmath>

namespace safeprio::reports {
namespace {

using ::testing::HasSubstr;

std::string error_of(const std::string& text) {
  try {
    CsvTable::parse(text, "dir/log.csv");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(Csv, ParsesColumnsByNameWithNaNCells) {
  const CsvTable t = CsvTable::parse("t, q_a1 ,alpha_x\n0,1.5,nan\n0.1,-2e-3,\r\n\n", "x.csv");
  EXPECT_EQ(t.rows(), 2u);
  EXPECT_EQ(t.column("q_a1")[1], -2e-3);
  EXPECT_TRUE(std::isnan(t.column("alpha_x")[0]));
  EXPECT_TRUE(std::isnan(t.column("alpha_x")[1]));
  EXPECT_EQ(t.names_with_prefix("q_"), std::vector<std::string>{"q_a1"});
  EXPECT_THAT(std::string([&] {
                try {
                  t.column("u_a1");
                } catch (const InputError& e) {
                  return std::string(e.what());
                }
                return std::string();
              }()),
              HasSubstr("x.csv: no column 'u_a1'"));
}

TEST(Csv, BadInputNamesTheFileLineAndColumn) {
  EXPECT_THAT(error_of(""), HasSubstr("dir/log.csv: empty file"));
  EXPECT_THAT(error_of("a,b\n1,2\n3\n"), HasSubstr("dir/log.csv:3: 1 cells, expected 2"));
  EXPECT_THAT(error_of("a,b\n1,x2\n"), HasSubstr("dir/log.csv:2: column 'b': 'x2' is not a number"));
  EXPECT_THAT(error_of("a,,b\n"), HasSubstr("empty column name"));
  EXPECT_THROW(CsvTable::read("/nonexistent/best_rollout.csv"), InputError);
}

TEST(Csv, HeaderOnlyTableHasNoRows) {
  const CsvTable t = CsvTable::parse("a,b\n", "h.csv");
  EXPECT_EQ(t.rows(), 0u);
  EXPECT_TRUE(t.has("b"));
}

}  // namespace
}  // namespace safeprio::reports
