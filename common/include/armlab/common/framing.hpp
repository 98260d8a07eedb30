// Length-delimited framing of messages on a byte stream, as protobuf's
// writeDelimitedTo/parseDelimitedFrom use it: a base-128 varint length, then the payload.
// I/O free; the caller parses each payload (protobuf or anything else).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace armlab {

// Appends varint(len(payload)) + payload to `out`.
void append_frame(std::string& out, std::string_view payload);
// Appends the varint length of a payload of `size` bytes (the payload is the caller's).
void append_frame_header(std::string& out, std::size_t size);
// Bytes append_frame_header writes for `size` (1 to 10).
[[nodiscard]] std::size_t frame_header_size(std::size_t size) noexcept;

// Splits an incoming stream into frames; its buffer grows only as bytes are fed, never to a
// length the stream merely announces. A frame longer than the limit poisons the stream
// (kTooLarge) unless the caller skips it: skip() then drops its bytes as they arrive, without
// buffering them, and next() reports kSkipped once the last of them has gone.
class FrameDecoder {
 public:
  explicit FrameDecoder(std::size_t max_frame = 16U << 20) : max_frame_(max_frame) {}

  void feed(std::span<const char> bytes) { feed(std::string_view(bytes.data(), bytes.size())); }
  void feed(std::string_view bytes);

  enum class Status : std::uint8_t { kFrame, kNeedMore, kTooLarge, kBadLength, kSkipped };
  // On kFrame, `payload` holds the next frame (a view into the decoder, valid until the
  // next call). On kSkipped, the first bytes (up to kSkippedHead) of the frame skipped.
  [[nodiscard]] Status next(std::string_view& payload);
  // After kTooLarge: read past that frame instead of poisoning the stream.
  void skip();

  static constexpr std::size_t kSkippedHead = 32;  // [bytes] kept of a skipped frame
  [[nodiscard]] std::size_t buffered() const noexcept { return buffer_.size() - consumed_; }
  [[nodiscard]] std::size_t max_frame() const noexcept { return max_frame_; }
  // The length announced by the frame kTooLarge or kSkipped last reported.
  [[nodiscard]] std::uint64_t oversized_length() const noexcept { return oversized_; }
  // Bytes of the skipped frame still to come (0 when not skipping).
  [[nodiscard]] std::uint64_t skipping() const noexcept { return skip_left_; }

 private:
  void keep_head(std::string_view bytes);
  static constexpr std::size_t kKeptCapacity = 64U << 10;  // [bytes] kept once the buffer empties

  std::string buffer_;
  std::size_t consumed_ = 0;
  std::size_t max_frame_;
  std::uint64_t oversized_ = 0;
  std::size_t oversized_at_ = 0;  // where the oversized frame's payload starts in buffer_
  std::uint64_t skip_left_ = 0;
  bool skipped_ = false;  // a skip has ended and next() has not reported it yet
  std::string head_;      // first bytes of the frame being skipped
};

}  // namespace armlab
