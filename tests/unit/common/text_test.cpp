// valid_utf8 (common/text.hpp): what may leave a process as protobuf or JSON text.
#include "armlab/common/text.hpp"

#include <gtest/gtest.h>

namespace armlab {
namespace {

TEST(ValidUtf8, ValidTextIsKeptAsItIs) {
  const std::string text =
      "joint 'elbow' at 0.5 rad; 20 \xC2\xB0"
      "C; \xE2\x82\xAC; \xF0\x9F\xA4\x96; tab\there";
  EXPECT_EQ(valid_utf8(text), text);
  EXPECT_EQ(valid_utf8(std::string("nul \0 kept", 10)), std::string("nul \0 kept", 10));
  EXPECT_EQ(valid_utf8(""), "");
  // The ends of the ranges: U+07FF, U+FFFF, U+10FFFF, and U+D7FF just below the surrogates
  for (const char* ok : {"\xDF\xBF", "\xEF\xBF\xBF", "\xF4\x8F\xBF\xBF", "\xED\x9F\xBF"}) {
    EXPECT_EQ(valid_utf8(ok), ok) << ok;
  }
}

TEST(ValidUtf8, EachByteOutsideASequenceIsWrittenInHex) {
  // A lead byte alone, as yaml-cpp quotes it
  EXPECT_EQ(valid_utf8("unknown escape character: \xF4"), "unknown escape character: \\xF4");
  // A continuation byte alone; a truncated sequence (each of its bytes)
  EXPECT_EQ(valid_utf8("a\x80z"), "a\\x80z");
  EXPECT_EQ(valid_utf8("\xE2\x82"), "\\xE2\\x82");
  // Overlong forms, a surrogate, above U+10FFFF, bytes never used
  EXPECT_EQ(valid_utf8("\xC0\xAF"), "\\xC0\\xAF");
  EXPECT_EQ(valid_utf8("\xE0\x80\xAF"), "\\xE0\\x80\\xAF");
  EXPECT_EQ(valid_utf8("\xED\xA0\x80"), "\\xED\\xA0\\x80");
  EXPECT_EQ(valid_utf8("\xF4\x90\x80\x80"), "\\xF4\\x90\\x80\\x80");
  EXPECT_EQ(valid_utf8("\xFF\xFE"), "\\xFF\\xFE");
  // A bad byte does not take the valid character after it
  EXPECT_EQ(valid_utf8("\xF4\xE2\x82\xAC"), "\\xF4\xE2\x82\xAC");
}

TEST(InvalidUtf8At, TheOffsetOfTheFirstBadByteOrNposWhenAllIsValid) {
  constexpr std::size_t kAllValid = std::string_view::npos;
  EXPECT_EQ(invalid_utf8_at(""), kAllValid);
  EXPECT_EQ(invalid_utf8_at("elbow \xE2\x82\xAC \xF0\x9F\xA4\x96"), kAllValid);
  EXPECT_EQ(invalid_utf8_at("elb\xF4w"), 3u);
  EXPECT_EQ(invalid_utf8_at("\xE2\x82\xAC\xE2\x82"), 3u);  // a truncated second character
  EXPECT_EQ(invalid_utf8_at("ok \xED\xA0\x80"), 3u);       // a surrogate
  EXPECT_EQ(invalid_utf8_at("\xC0\xAF"), 0u);              // overlong
}

}  // namespace
}  // namespace armlab
