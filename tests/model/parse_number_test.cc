// The one strict number parser and the one number format (model/io/parse_number.h).
#include "model/io/parse_number.h"

#include <string>
#include <vector>

#include "model/io/yaml_node.h"

#include <gtest/gtest.h>

#include <cfloat>
#include <cstdlib>

namespace avs::io {
namespace {

TEST(ParseNumber, AcceptsDecimalNumbers) {
  EXPECT_EQ(*ParseDouble("12"), 12.0);
  EXPECT_EQ(*ParseDouble("-0.5"), -0.5);
  EXPECT_EQ(*ParseDouble("+3"), 3.0);
  EXPECT_EQ(*ParseDouble("1e-3"), 1e-3);
  EXPECT_EQ(*ParseDouble(".5"), 0.5);
  EXPECT_EQ(*ParseDouble("4.9e-324"), 4.9e-324);  // subnormal: a number (issue 16)
  EXPECT_EQ(*ParseDouble("1.7976931348623157e308"), DBL_MAX);
}

TEST(ParseNumber, RefusesWhatIsNotWhollyADecimalNumber) {
  for (const char* bad : {"", " 12", "12 ", "\t1", "0x1p3", "0x10", "inf", "-inf", "nan", "NaN", "infinity", "12mm",
                          "1,5", "--1", "+-1", "+", "-", "e3", "1e", "1e400", "-1e400"})
    EXPECT_FALSE(ParseDouble(bad)) << "'" << bad << "'";
  std::string why;
  EXPECT_FALSE(ParseDouble("1e400", &why));
  EXPECT_EQ(why, "number out of range");
}

TEST(ParseNumber, Integers) {
  EXPECT_EQ(*ParseInteger("-12"), -12);
  EXPECT_EQ(*ParseInteger("+7"), 7);
  EXPECT_EQ(*ParseInteger("4294967296"), 4294967296LL);
  for (const char* bad : {"", " 1", "1 ", "1e3", "12.0", "0x10", "99999999999999999999", "1_000"})
    EXPECT_FALSE(ParseInteger(bad)) << "'" << bad << "'";
}

TEST(ExactNumber, ShortestRoundTrip) {
  for (double v : {0.1, 1.0 / 3, 25.4, -1e-300, 4.9e-324, DBL_MAX, 0.1 + 1e-13}) {
    const std::string s = ExactNumber(v);
    EXPECT_EQ(std::strtod(s.c_str(), nullptr), v) << s;
    EXPECT_EQ(*ParseDouble(s), v) << s;
  }
  EXPECT_EQ(ExactNumber(0.1), "0.1");
  EXPECT_EQ(ExactNumber(25.4), "25.4");
}

}  // namespace
}  // namespace avs::io

// Number tables (YamlNode::ForEachNumberRow): the block form avs writes and the list form earlier
// files hold give the same rows, each with its own file line; a bad cell names line and column.
namespace avs::io {
namespace {
struct Row {
  int line;
  std::vector<double> v;
};
std::vector<Row> Rows(const std::string& text, int columns) {
  std::vector<Row> out;
  YamlNode::LoadString(text, "t.yaml")["t"].ForEachNumberRow(columns, "[a, b, c]", [&](const NumberRow& r) {
    Row row{r.line(), {}};
    for (int k = 0; k < r.size(); ++k) row.v.push_back(r.Double(k));
    out.push_back(row);
  });
  return out;
}
std::string TableError(const std::string& text, int columns) {
  try {
    Rows(text, columns);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST(NumberTable, BlockAndListFormsGiveTheSameRowsAndLines) {
  const std::vector<Row> block = Rows("x: 1\nt: |\n  1 2 3.5\n\n  -4  5e-3\t6\nz: 2\n", 3);
  ASSERT_EQ(block.size(), 2u);
  EXPECT_EQ(block[0].line, 3);
  EXPECT_EQ(block[1].line, 5);  // the blank line 4 is skipped, not renumbered
  EXPECT_EQ(block[1].v, (std::vector<double>{-4, 5e-3, 6}));
  const std::vector<Row> list = Rows("x: 1\nt:\n  - [1, 2, 3.5]\n  - [-4, 5e-3, 6]\n", 3);
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].v, block[0].v);
  EXPECT_EQ(list[1].v, block[1].v);
  EXPECT_EQ(list[1].line, 4);
  EXPECT_TRUE(Rows("t: []\n", 3).empty());
}

TEST(NumberTable, BadRowsAreRefusedWithLineAndColumn) {
  EXPECT_NE(TableError("t: |\n  1 2 3\n  1 2\n", 3).find("t.yaml:3: t[1]: expected 3 numbers [a, b, c], got 2"),
            std::string::npos)
      << TableError("t: |\n  1 2 3\n  1 2\n", 3);
  const std::string bad = TableError("t: |\n  1 2 3\n  1 x 3\n", 3);
  EXPECT_NE(bad.find("t.yaml:3: t[1]: column 2: expected a number, got 'x'"), std::string::npos) << bad;
  EXPECT_NE(TableError("t: |\n  1 2 nan\n", 3).find("column 3"), std::string::npos);
  EXPECT_NE(TableError("t: 5\n", 3).find("expected 3 numbers"), std::string::npos);
  EXPECT_NE(TableError("t: {a: 1}\n", 3).find("expected a table [a, b, c]"), std::string::npos);
  EXPECT_NE(TableError("t:\n  - [1, [2], 3]\n", 3).find("expected a number"), std::string::npos);
  // An integer column is range-checked like a YamlNode integer.
  try {
    YamlNode::LoadString("t: |\n  1 2147483648\n", "t.yaml")["t"].ForEachNumberRow(2, "[a, b]", [](const NumberRow& r) {
      r.Int(1, 0, 2147483647);
    });
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("t.yaml:2: t[0]: column 2: expected an integer from 0 to 2147483647"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace avs::io
