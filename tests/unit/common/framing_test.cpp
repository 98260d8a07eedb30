// Unit tests of the varint length-delimited framing (protobuf writeDelimitedTo style).
#include "armlab/common/framing.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <ostream>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace armlab {

using Status = FrameDecoder::Status;

static const char* name(Status s) {
  switch (s) {
    case Status::kFrame:
      return "kFrame";
    case Status::kNeedMore:
      return "kNeedMore";
    case Status::kTooLarge:
      return "kTooLarge";
    case Status::kBadLength:
      return "kBadLength";
    case Status::kSkipped:
      return "kSkipped";
  }
  return "?";
}

// Lets gtest print a Status by name (found by argument-dependent lookup in armlab).
static void PrintTo(Status s, std::ostream* os) {
  *os << name(s);
}

namespace {

// A payload whose bytes depend on size and position, so a shifted frame shows.
std::string payload_of(std::size_t size) {
  std::string p(size, '\0');
  for (std::size_t i = 0; i < size; ++i) p[i] = static_cast<char>((i * 31 + size) & 0xFF);
  return p;
}

std::size_t varint_size(std::size_t n) {
  std::size_t bytes = 1;
  while (n >= 0x80) {
    n >>= 7;
    ++bytes;
  }
  return bytes;
}

constexpr std::size_t kSizes[] = {0, 1, 127, 128, 300, 16383, 16384, 70000};

TEST(Framing, HeaderIsAVarintOfThePayloadSize) {
  std::string out;
  append_frame(out, payload_of(300));
  // 300 = 0b10'0101100 -> AC 02
  ASSERT_EQ(302U, out.size());
  EXPECT_EQ(0xAC, static_cast<std::uint8_t>(out[0]));
  EXPECT_EQ(0x02, static_cast<std::uint8_t>(out[1]));
  for (const std::size_t size : kSizes) {
    std::string frame;
    append_frame(frame, payload_of(size));
    EXPECT_EQ(varint_size(size) + size, frame.size()) << "payload " << size;
  }
  std::string empty;
  append_frame(empty, "");
  EXPECT_EQ(std::string(1, '\0'), empty);
}

TEST(Framing, RoundTripOfEachSizeInOneFeed) {
  for (const std::size_t size : kSizes) {
    // Given one frame of `size` bytes
    std::string stream;
    const std::string payload = payload_of(size);
    append_frame(stream, payload);
    // When the decoder gets it at once
    FrameDecoder d;
    d.feed(std::string_view(stream));
    std::string_view got;
    // Then it yields exactly that payload, then wants more
    ASSERT_EQ(Status::kFrame, d.next(got)) << "payload " << size;
    EXPECT_EQ(size, got.size());
    EXPECT_TRUE(got == payload) << "payload " << size << " differs";
    EXPECT_EQ(Status::kNeedMore, d.next(got)) << "payload " << size;
    EXPECT_EQ(0U, d.buffered());
  }
}

TEST(Framing, RoundTripFedByteByByte) {
  // Given every size back to back in one stream
  std::string stream;
  for (const std::size_t size : kSizes) append_frame(stream, payload_of(size));
  // When it is fed one byte at a time, asking for a frame after each byte
  FrameDecoder d;
  std::vector<std::string> frames;
  std::size_t need_more = 0;
  for (const char c : stream) {
    d.feed(std::string_view(&c, 1));
    std::string_view got;
    for (;;) {
      const Status s = d.next(got);
      if (s == Status::kNeedMore) {
        ++need_more;
        break;
      }
      ASSERT_EQ(Status::kFrame, s) << name(s) << " after " << frames.size() << " frames";
      frames.emplace_back(got);
    }
  }
  // Then each frame arrives once, whole and in order
  ASSERT_EQ(std::size(kSizes), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(kSizes[i], frames[i].size()) << "frame " << i;
    EXPECT_TRUE(frames[i] == payload_of(kSizes[i])) << "frame " << i << " differs";
  }
  EXPECT_EQ(stream.size(), need_more);  // each byte ends with one kNeedMore
  EXPECT_EQ(0U, d.buffered());
}

TEST(Framing, RandomSplitsOfManyFrames) {
  std::mt19937 rng(7);
  std::string stream;
  std::vector<std::string> sent;
  for (int i = 0; i < 500; ++i) {
    sent.push_back(payload_of(rng() % 3 == 0 ? rng() % 2000 : rng() % 130));
    append_frame(stream, sent.back());
  }
  FrameDecoder d;
  std::vector<std::string> got;
  std::size_t at = 0;
  while (at < stream.size()) {
    const std::size_t n = std::min<std::size_t>(1 + rng() % 700, stream.size() - at);
    d.feed(std::string_view(stream).substr(at, n));
    at += n;
    std::string_view frame;
    Status s;
    while ((s = d.next(frame)) == Status::kFrame) got.emplace_back(frame);
    ASSERT_EQ(Status::kNeedMore, s) << name(s);
  }
  ASSERT_EQ(sent.size(), got.size());
  for (std::size_t i = 0; i < sent.size(); ++i) EXPECT_TRUE(sent[i] == got[i]) << "frame " << i;
}

TEST(Framing, FeedsCharSpans) {
  std::string stream;
  append_frame(stream, "abc");
  const std::vector<char> bytes(stream.begin(), stream.end());
  FrameDecoder d;
  d.feed(std::span<const char>(bytes));
  std::string_view got;
  ASSERT_EQ(Status::kFrame, d.next(got));
  EXPECT_EQ("abc", got);
}

TEST(Framing, FrameOverTheLimitIsTooLarge) {
  // Given a decoder limited to 100-byte frames
  FrameDecoder d(100);
  EXPECT_EQ(100U, d.max_frame());
  std::string stream;
  append_frame(stream, payload_of(100));
  append_frame(stream, payload_of(101));
  d.feed(std::string_view(stream));
  std::string_view got;
  // Then a frame of exactly the limit passes
  ASSERT_EQ(Status::kFrame, d.next(got));
  EXPECT_EQ(100U, got.size());
  // And one byte more is refused as soon as its length is known, and stays refused
  EXPECT_EQ(Status::kTooLarge, d.next(got));
  EXPECT_EQ(Status::kTooLarge, d.next(got));
  // Even when only the length header has arrived
  FrameDecoder early(100);
  early.feed(std::string_view(stream).substr(101, 1));  // 101 = 0x65, a one-byte varint
  EXPECT_EQ(Status::kTooLarge, early.next(got));
}

TEST(Framing, AFrameOverTheLimitCanBeSkippedWithoutBufferingIt) {
  // Given a 100-byte limit and a 5,000-byte frame between two small ones, fed in 7-byte
  // pieces
  std::string stream;
  append_frame(stream, "before");
  std::string big = payload_of(5000);
  big[0] = 'H';
  append_frame(stream, big);
  append_frame(stream, "after");
  FrameDecoder d(100);
  std::vector<std::string> frames;
  std::vector<std::string> skipped;
  std::size_t most_buffered = 0;
  std::uint64_t announced = 0;
  std::string_view got;
  for (std::size_t at = 0; at < stream.size(); at += 7) {
    d.feed(std::string_view(stream).substr(at, 7));
    most_buffered = std::max(most_buffered, d.buffered());
    for (;;) {
      const Status s = d.next(got);
      if (s == Status::kNeedMore) break;
      if (s == Status::kTooLarge) {
        announced = d.oversized_length();
        d.skip();
      } else if (s == Status::kSkipped) {
        skipped.emplace_back(got);
      } else {
        ASSERT_EQ(Status::kFrame, s);
        frames.emplace_back(got);
      }
    }
  }
  // Then the frames around it arrive whole, the big one is reported once with its length and
  // first bytes, and the decoder never held more than a piece of it
  EXPECT_EQ(frames, (std::vector<std::string>{"before", "after"}));
  ASSERT_EQ(skipped.size(), 1U);
  EXPECT_EQ(skipped[0], big.substr(0, FrameDecoder::kSkippedHead));
  EXPECT_EQ(announced, 5000U);
  EXPECT_LE(most_buffered, 14U) << "bytes of the skipped frame were buffered";
  EXPECT_EQ(d.skipping(), 0U);

  // And a whole oversized frame fed at once is skipped at once
  FrameDecoder whole(100);
  whole.feed(std::string_view(stream));
  ASSERT_EQ(Status::kFrame, whole.next(got));
  ASSERT_EQ(Status::kTooLarge, whole.next(got));
  whole.skip();
  ASSERT_EQ(Status::kSkipped, whole.next(got));
  ASSERT_EQ(Status::kFrame, whole.next(got));
  EXPECT_EQ(got, "after");
}

TEST(Framing, OverLongVarintIsABadLength) {
  std::string_view got;
  // Given ten continuation bytes (more than a 64-bit varint holds)
  const std::string ten(10, static_cast<char>(0x80));
  FrameDecoder d;
  d.feed(std::string_view(ten));
  EXPECT_EQ(Status::kBadLength, d.next(got));
  EXPECT_EQ(Status::kBadLength, d.next(got));
  // A ten-byte varint whose last byte carries bits beyond 64 overflows: a bad length, not
  // a frame of the wrapped-around size (2^64 would wrap to 0 here).
  const std::string overflow = std::string(9, static_cast<char>(0x80)) + '\x02';
  FrameDecoder wraps;
  wraps.feed(std::string_view(overflow));
  EXPECT_EQ(Status::kBadLength, wraps.next(got));
  // While 2^64 - 1, the largest ten-byte varint, is just too large.
  const std::string largest = std::string(9, static_cast<char>(0xFF)) + '\x01';
  FrameDecoder max;
  max.feed(std::string_view(largest));
  EXPECT_EQ(Status::kTooLarge, max.next(got));
  // Nine continuation bytes could still end: more is needed
  FrameDecoder nine;
  nine.feed(std::string_view(ten).substr(0, 9));
  EXPECT_EQ(Status::kNeedMore, nine.next(got));
  // A partial header or payload also just needs more
  std::string stream;
  append_frame(stream, payload_of(300));
  FrameDecoder partial;
  partial.feed(std::string_view(stream).substr(0, 1));
  EXPECT_EQ(Status::kNeedMore, partial.next(got));
  partial.feed(std::string_view(stream).substr(1, 200));
  EXPECT_EQ(Status::kNeedMore, partial.next(got));
  partial.feed(std::string_view(stream).substr(201));
  ASSERT_EQ(Status::kFrame, partial.next(got));
  EXPECT_EQ(300U, got.size());
}

}  // namespace
}  // namespace armlab
