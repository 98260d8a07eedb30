#include "armlab/common/framing.hpp"

#include <algorithm>

namespace armlab {

void append_frame_header(std::string& out, std::size_t size) {
  std::uint64_t n = size;
  while (n >= 0x80) {
    out.push_back(static_cast<char>((n & 0x7F) | 0x80));
    n >>= 7;
  }
  out.push_back(static_cast<char>(n));
}

std::size_t frame_header_size(std::size_t size) noexcept {
  std::size_t bytes = 1;
  for (std::uint64_t n = size; n >= 0x80; n >>= 7) ++bytes;
  return bytes;
}

void append_frame(std::string& out, std::string_view payload) {
  append_frame_header(out, payload.size());
  out.append(payload);
}

void FrameDecoder::keep_head(std::string_view bytes) {
  if (head_.size() < kSkippedHead) head_.append(bytes.substr(0, kSkippedHead - head_.size()));
}

void FrameDecoder::feed(std::string_view bytes) {
  if (skip_left_ > 0) {
    const std::size_t n =
        static_cast<std::size_t>(std::min<std::uint64_t>(bytes.size(), skip_left_));
    keep_head(bytes.substr(0, n));
    skip_left_ -= n;
    skipped_ = skip_left_ == 0;
    bytes.remove_prefix(n);
  }
  buffer_.append(bytes);
}

void FrameDecoder::skip() {
  // The part of the frame already buffered goes now, the rest as feed() brings it.
  const std::size_t have = buffer_.size() - oversized_at_;
  const std::size_t drop = static_cast<std::size_t>(std::min<std::uint64_t>(have, oversized_));
  head_.clear();
  keep_head(std::string_view(buffer_).substr(oversized_at_, drop));
  consumed_ = oversized_at_ + drop;
  skip_left_ = oversized_ - drop;
  skipped_ = skip_left_ == 0;
}

FrameDecoder::Status FrameDecoder::next(std::string_view& payload) {
  // Drop what earlier frames used once it is a good share of the buffer; a buffer that grew
  // for a large frame is given back once empty.
  if (consumed_ > 0 && consumed_ * 2 >= buffer_.size()) {
    buffer_.erase(0, consumed_);
    consumed_ = 0;
    if (buffer_.empty() && buffer_.capacity() > kKeptCapacity) std::string().swap(buffer_);
  }
  if (skip_left_ > 0) return Status::kNeedMore;
  if (skipped_) {
    skipped_ = false;
    payload = head_;
    return Status::kSkipped;
  }
  std::uint64_t length = 0;
  std::size_t at = consumed_;
  for (int shift = 0;; shift += 7) {
    if (shift > 63) return Status::kBadLength;
    if (at >= buffer_.size()) return Status::kNeedMore;
    const auto byte = static_cast<std::uint8_t>(buffer_[at++]);
    // The tenth byte holds bit 63 only; more would wrap around to a small, wrong length.
    if (shift == 63 && (byte & 0x7EU) != 0) return Status::kBadLength;
    length |= std::uint64_t{byte & 0x7FU} << shift;
    if ((byte & 0x80U) == 0) break;
  }
  if (length > max_frame_) {
    oversized_ = length;
    oversized_at_ = at;
    return Status::kTooLarge;
  }
  if (buffer_.size() - at < length) return Status::kNeedMore;
  payload = std::string_view(buffer_).substr(at, static_cast<std::size_t>(length));
  consumed_ = at + static_cast<std::size_t>(length);
  return Status::kFrame;
}

}  // namespace armlab
