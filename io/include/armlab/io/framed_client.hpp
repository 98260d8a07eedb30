// Length-delimited messages over TCP, client side, blocking: connect with a deadline, send a
// message, read the next one with a deadline. The counterpart of FramedServer.
//
// Errors are IoError / ProtocolError named "<label> host:port: ...". A frame longer than the
// cap or with a broken length varint closes the connection: the stream cannot resynchronise.
// Threads: one thread may read while others send (sends are serialised); shutdown() may be
// called from any thread and wakes a blocked read.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

namespace google::protobuf {
class MessageLite;
}  // namespace google::protobuf

namespace armlab::io {

class FramedClient {
 public:
  // Connects to host:port (a name or an address) within `timeout`; throws IoError.
  FramedClient(std::string label, const std::string& host, std::uint16_t port,
               std::chrono::milliseconds timeout, std::size_t max_message = 16U << 20);
  ~FramedClient();
  FramedClient(const FramedClient&) = delete;
  FramedClient& operator=(const FramedClient&) = delete;

  // "<label> host:port", for the caller's own messages.
  [[nodiscard]] const std::string& where() const noexcept;

  // Frames and writes one payload, blocking until it is written; throws IoError.
  void send(std::string_view payload);
  void send(const google::protobuf::MessageLite& message);

  enum class Read : std::uint8_t { kMessage, kTimeout, kUnparsed };
  // Waits up to `timeout` for the next frame. On kMessage `payload` views it (valid until the
  // next read). Throws IoError when the connection ends or fails, ProtocolError on a frame
  // too large or with a bad length.
  [[nodiscard]] Read read_frame(std::string_view& payload, std::chrono::milliseconds timeout);
  // The same, parsed into `message`: kUnparsed when the frame is not such a message (the
  // stream stays usable).
  [[nodiscard]] Read read(google::protobuf::MessageLite& message,
                          std::chrono::milliseconds timeout);

  // Ends the connection in both directions (a blocked read returns with IoError).
  void shutdown() noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace armlab::io
