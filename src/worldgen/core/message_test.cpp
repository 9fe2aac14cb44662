#include <worldgen/core/message.h>

#include <gtest/gtest.h>

namespace wg {

TEST(Message, ControlCharactersAndInvalidUtf8AreEscaped) {
  EXPECT_EQ(quote("a\nb\x1b[31m"), "a\\x0ab\\x1b[31m");
  EXPECT_EQ(quote(std::string_view("x\0y", 3)), "x\\x00y");
  EXPECT_EQ(quote("\x7f"), "\\x7f");
  // valid multi-byte characters pass, broken ones do not: a lone continuation byte, an
  // overlong '/' (C0 AF), a surrogate (ED A0 80), a truncated 3-byte sequence
  EXPECT_EQ(quote("é°"), "é°");
  EXPECT_EQ(quote("\x80"), "\\x80");
  EXPECT_EQ(quote("\xc0\xaf"), "\\xc0\\xaf");
  EXPECT_EQ(quote("\xed\xa0\x80"), "\\xed\\xa0\\x80");
  EXPECT_EQ(quote("\xe2\x82"), "\\xe2\\x82");
  // printable() keeps the lines of a message, escapes the rest
  EXPECT_EQ(printable("one\ntwo\tthree\r"), "one\ntwo\tthree\\x0d");
}

TEST(Message, LongTextIsCutWithItsLengthStated) {
  const std::string big(1'700'000'000 / 1000, ' ');  // the 1.7 GB grid-type field, scaled down
  const std::string q = quote(big);
  EXPECT_EQ(q, std::string(kQuoteMax, ' ') + "… (" + std::to_string(big.size() - kQuoteMax) + " more bytes)");
  const std::string p = printable(std::string(5000, '\x01'));
  // every byte becomes a 4-byte escape: 250 of them fit in 1000
  EXPECT_EQ(p.substr(0, 8), "\\x01\\x01");
  EXPECT_EQ(p, [] { std::string s; for (int i = 0; i < 250; ++i) s += "\\x01"; return s + "… (4750 more bytes)"; }());
  // a cut never splits a character: 'é' is 2 bytes, 201 bytes of them hold 100
  std::string accents;
  for (int i = 0; i < 150; ++i) accents += "é";
  std::string odd = "a" + accents;  // 301 bytes: the cut after 'a' + 99 'é' (199 bytes)
  EXPECT_EQ(quote(accents), accents.substr(0, 200) + "… (100 more bytes)");
  EXPECT_EQ(quote(odd), odd.substr(0, 199) + "… (102 more bytes)");
}

}  // namespace wg
