#include "flexvi/core/text.h"

#include <gtest/gtest.h>

namespace flexvi {
namespace {

TEST(TextTest, NumbersAreReadWhole) {
  double v = 0;
  EXPECT_TRUE(ParseFiniteDouble(" 2.5 ", &v));
  EXPECT_EQ(v, 2.5);
  EXPECT_TRUE(ParseFiniteDouble("-1e-3\r", &v));
  EXPECT_EQ(v, -1e-3);
  for (const char* bad : {"", "1abc", "nan", "inf", "-inf", "1e400", "0x10", "1,5", "1 2", "--1"})
    EXPECT_FALSE(ParseFiniteDouble(bad, &v)) << bad;
  EXPECT_FALSE(ParseFiniteDouble(std::string(400, '9'), &v));
  long i = 0;
  EXPECT_TRUE(ParseBoundedInt("9", 0, 1000, &i));
  EXPECT_EQ(i, 9);
  for (const char* bad : {"2147483648", "-1", "1001", "", "9x", "99999999999999999999999"})
    EXPECT_FALSE(ParseBoundedInt(bad, 0, 1000, &i)) << bad;
}

TEST(TextTest, QuotesAreShortAndPrintable) {
  const std::string big(130000, 'a');
  const std::string q = Quote(big);
  EXPECT_LT(q.size(), 120u);
  EXPECT_NE(q.find("130000 bytes"), std::string::npos);
  EXPECT_EQ(Quote("a\nb\xff"), "'a\\x0Ab\\xFF'");
  EXPECT_EQ(Quote("\xc2\xb5m"), "'\xc2\xb5m'");  // UTF-8 stays as it is.
  EXPECT_TRUE(IsValidUtf8("img_\xc2\xb5.png"));
  EXPECT_FALSE(IsValidUtf8("img_\xff.png"));
  EXPECT_FALSE(IsValidUtf8("\xed\xa0\x80"));  // A UTF-16 surrogate.
  EXPECT_EQ(ShortReason("[json.exception.parse_error.101] parse error at line 1"), "parse error at line 1");
}

}  // namespace
}  // namespace flexvi
