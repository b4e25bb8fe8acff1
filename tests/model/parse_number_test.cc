// The one strict number parser and the one number format (model/io/parse_number.h).
#include "model/io/parse_number.h"

#include <string>
#include <vector>

#include "model/io/input_file.h"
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

// LoadString's fast path for literal blocks (model/io/yaml_node.cc, BlankLiteralBlocks): the
// content of a plain block is taken out of the text before yaml-cpp reads it and put back into
// the tree. Every file must read exactly as yaml-cpp alone reads it (every node, text, key, line
// and error: detail::CompareWithYamlCpp parses both ways); where the fast path applies, it must
// be taken (or the speed of docs/performance.md is lost without a test noticing).
namespace avs::io {
namespace {

struct BlockCase {
  const char* text;
  size_t taken;  // blocks the fast path takes out (0: the original text is read)
};

TEST(LiteralBlockFastPath, ReadsEveryFileAsYamlCppAlone) {
  const BlockCase cases[] = {
      {"x: 1\nt: |\n  1 2 3.5\n\n  -4  5e-3\t6\nz: 2\n", 1},  // an empty line inside, a tab
      {"images:\n  - path: a\n    tags: |\n      0 1 2\n      3 4 5\n    points: []\n  - path: b\n    tags: |\n      7 8 9\n", 2},
      {"corners:\n  \"left\": |\n    0 0 1.5 2.5\n  \"right\": []\n", 1},  // a quoted key
      {"- t: |\n    1 2\n  u: 3\n", 1},        // a map in a list: the key's column is 2
      {"- t: |\n   1\n", 1},
      {"- t: |\n  1\n", 0},                     // not indented beyond the key: not the block's
      {"t: |\n  a\n    b\n  c\nu: 1\n", 1},     // more indented lines keep their spaces
      {"t: |\n  1\n\n  2\n\nu: 1\n", 1},        // trailing empty lines stay in the text
      {"t: |\n  1\n\n\n", 1},
      {"t: |\n  1\n  # not a comment\n", 1},
      {"t: |\n  1 2   \n  3\t\n", 1},           // trailing blanks are text
      {"images:\n- tags: |\n    1 2\n  points: []\n", 1},  // a list as deep as its key
      {"- - t: |\n      1\n", 1},
      {"t: |\n  1\n  # x\n # less indented: a comment\nu: 1\n", 0},  // the cut text would make it the block's
      {"a-b.c_d: |\n  1\n", 1},
      {"a: &x\n  t: |\n    1 2\nb: *x\n", 1},  // an alias reaches the block twice
      {"t: |\n  1\n---\nu: 2\n", 1},            // a second document (yaml-cpp reads the first)
      {"t: |\n  1\n...\n", 1},
      {"t: |\n    a\n  b\n", 0},                // less indented than the first line: yaml-cpp decides
      {"t: |\n  1 2\n  3 4", 0},                // the last line has no line break: yaml-cpp decides
      {"a: \"x\n  k: |\n   1 2\n  \"\nb: 1\n", 0},  // inside a quoted text
      {"a: [1,\n  k: |\n   1 2\n  ]\n", 0},     // inside a flow list
      {"a: {b: 1,\n k: |\n  1 2\n }\n", 0},
      {"t: |-\n  1\n", 0},                      // chomping and indentation indicators, comments:
      {"t: |+\n  1\n\n", 0},                    // left to yaml-cpp
      {"t: |2\n   1\n", 0},
      {"t: | # c\n  1\n", 0},
      {"t: >\n  1\n  2\n", 0},
      {"t: |\nu: 1\n", 0},
      {"t: |\n\n  1\n", 0},                     // a leading empty line
      {"t: |\r\n  1\r\n", 0},
      {"t: |\n\t1\n", 0},
      {"t: |\n  \xc3\xa9\n", 0},
      {"t: |\n   \n  1\n", 0},                  // a line of spaces: its own rules
      {"t: |\n  1\n      \nu: 1\n", 0},
      {"t: |\n  1\n \nu: 1\n", 0},
      {"t: |\n  1\n\n  \nu: 1\n", 0},
      {"t: |\n  1\n\tu: 1\n", 0},              // a tab or a carriage return where the block ends
      {"t: |\n  1\n\r\nu: 1\n", 0},
      {"t: |\n  1\n  2\r\nu: 1\n", 0},
      {"t: |\n  1\nt: 2\n", 0},                 // an error (duplicate key, invalid UTF-8 elsewhere, syntax):
      {"t: |\n  1\nu: \xff\n", 0},              // the original text is read, for yaml-cpp's own message
      {"t: |\n  1\n u: 2\n", 0},                // a syntax error after the block
      {"t: |\n  1\n  2\n: x\n", 0},
      {"? |\n  k\n: v\n", 0},
      {"\"t\\\"\": |\n  1\n", 0},              // an escape in the key
      {"t: a |\n  1\n", 0},
      {"t: |", 0},
      {"t: |\n", 0},
  };
  for (const BlockCase& c : cases) {
    EXPECT_EQ(detail::CompareWithYamlCpp(c.text), "") << c.text;
    EXPECT_EQ(detail::LiteralBlocksTakenOut(c.text), c.taken) << c.text;
  }
  // The values themselves, against YAML's rules (clip chomping: one final line break).
  const YamlNode a = YamlNode::LoadString("t: |\n  a\n    b\n\n  c\n\nu: 1\n", "t.yaml");
  EXPECT_EQ(a["t"].String(), "a\n  b\n\nc\n");
  EXPECT_EQ(a["t"].line(), 1);
  EXPECT_EQ(a["u"].line(), 7);
}

TEST(LiteralBlockFastPath, ShippedManifestsReadAsYamlCppAlone) {
  size_t taken = 0;
  for (const char* m : {"datasets/triclops-sim/manifest.yaml", "datasets/camera-sim/manifest.yaml",
                        "datasets/stereo-rig-sim/manifest.yaml", "datasets/eye-to-hand-sim/manifest.yaml",
                        "datasets/eye-to-hand-poses-sim/manifest.yaml",
                        "datasets/triclops-charuco-sim/manifest.yaml"}) {
    const std::string text = ReadInputFile(m);
    EXPECT_EQ(detail::CompareWithYamlCpp(text), "") << m;
    taken += detail::LiteralBlocksTakenOut(text);
  }
  // triclops-sim: 90 frames, 2 cameras, a block for every camera that sees corners.
  EXPECT_GE(taken, 180u);
}

}  // namespace
}  // namespace avs::io
