// The one strict number parser and the one number format (model/io/parse_number.h).
#include "model/io/parse_number.h"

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
