// The length-delimited frame decoder (common/src/framing.cpp), two ways. Raw: any bytes in
// any split; a frame is never over the limit and the decoder never holds more than it was
// fed. Round trip: payloads framed by append_frame come out whole and in order, in any
// split, each one over the limit reported (kTooLarge) and, when skipped, gone (kSkipped with
// its first bytes).
#include <fuzzer/FuzzedDataProvider.h>

#include <string>
#include <vector>

#include "armlab/common/framing.hpp"
#include "fuzz_support.hpp"

namespace {

using armlab::FrameDecoder;
using Status = FrameDecoder::Status;

void raw(FuzzedDataProvider& in, std::size_t max_frame) {
  FrameDecoder d(max_frame);
  std::size_t fed = 0;
  while (in.remaining_bytes() > 0) {
    const std::string chunk =
        in.ConsumeBytesAsString(in.ConsumeIntegralInRange<std::size_t>(1, 64));
    fed += chunk.size();
    d.feed(std::string_view(chunk));
    Status s = Status::kFrame;
    while (s != Status::kNeedMore && s != Status::kBadLength) {
      std::string_view payload;
      s = d.next(payload);
      if (s == Status::kFrame)
        ARMLAB_FUZZ_CHECK(payload.size() <= max_frame, "%zu-byte frame, limit %zu", payload.size(),
                          max_frame);
      if (s == Status::kSkipped)
        ARMLAB_FUZZ_CHECK(payload.size() <= FrameDecoder::kSkippedHead, "head of %zu bytes",
                          payload.size());
      if (s == Status::kTooLarge) {
        ARMLAB_FUZZ_CHECK(d.oversized_length() > max_frame, "length %llu, limit %zu",
                          static_cast<unsigned long long>(d.oversized_length()), max_frame);
        d.skip();
      }
    }
    ARMLAB_FUZZ_CHECK(d.buffered() <= fed, "%zu bytes buffered of %zu fed", d.buffered(), fed);
    if (s == Status::kBadLength) return;  // the stream is poisoned
  }
}

// The next status other than kNeedMore, feeding the stream's remaining bytes in pieces.
Status next_out(FrameDecoder& d, FuzzedDataProvider& in, const std::string& stream, std::size_t& at,
                std::string_view& payload) {
  for (;;) {
    const Status s = d.next(payload);
    if (s != Status::kNeedMore || at >= stream.size()) return s;
    const std::size_t n =
        std::min(stream.size() - at, in.ConsumeIntegralInRange<std::size_t>(1, 300));
    d.feed(std::string_view(stream).substr(at, n));
    at += n;
  }
}

void round_trip(FuzzedDataProvider& in, std::size_t max_frame) {
  std::vector<std::string> payloads;
  std::string stream;
  for (std::size_t i = in.ConsumeIntegralInRange<std::size_t>(1, 8); i > 0; --i) {
    std::string p = in.ConsumeBytesAsString(in.ConsumeIntegralInRange<std::size_t>(0, 300));
    p.resize(p.size() + in.ConsumeIntegralInRange<std::size_t>(0, 3) * 100, 'x');
    armlab::append_frame(stream, p);
    payloads.push_back(std::move(p));
  }
  FrameDecoder d(max_frame);
  std::size_t at = 0;
  for (std::size_t i = 0; i < payloads.size(); ++i) {
    const std::string& want = payloads[i];
    std::string_view got;
    Status s = next_out(d, in, stream, at, got);
    if (want.size() <= max_frame) {
      ARMLAB_FUZZ_CHECK(s == Status::kFrame && got == want,
                        "frame %zu: status %d, %zu bytes for %zu", i, static_cast<int>(s),
                        got.size(), want.size());
      continue;
    }
    ARMLAB_FUZZ_CHECK(s == Status::kTooLarge && d.oversized_length() == want.size(),
                      "frame %zu of %zu bytes over %zu: status %d", i, want.size(), max_frame,
                      static_cast<int>(s));
    d.skip();
    s = next_out(d, in, stream, at, got);
    ARMLAB_FUZZ_CHECK(s == Status::kSkipped && got == std::string_view(want).substr(0, 32),
                      "frame %zu: status %d after skip, head of %zu bytes", i, static_cast<int>(s),
                      got.size());
  }
  std::string_view rest;
  ARMLAB_FUZZ_CHECK(next_out(d, in, stream, at, rest) == Status::kNeedMore && d.buffered() == 0,
                    "%zu bytes left over", d.buffered());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const bool framed = in.ConsumeBool();
  const std::size_t max_frame = in.ConsumeIntegralInRange<std::size_t>(0, 512);
  if (framed) {
    round_trip(in, max_frame);
  } else {
    raw(in, max_frame);
  }
  return 0;
}
