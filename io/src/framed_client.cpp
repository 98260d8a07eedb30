#include "armlab/io/framed_client.hpp"

#include <google/protobuf/message_lite.h>
#include <poll.h>

#include <algorithm>
#include <asio.hpp>
#include <cerrno>
#include <climits>
#include <mutex>
#include <vector>

#include "armlab/common/error.hpp"
#include "armlab/common/framing.hpp"

namespace armlab::io {

namespace {

constexpr std::size_t kReadChunk = 65536;  // [bytes]

}  // namespace

struct FramedClient::Impl {
  asio::io_context io;
  asio::ip::tcp::socket socket{io};
  std::string where;
  FrameDecoder decoder;
  std::vector<char> chunk = std::vector<char>(kReadChunk);
  std::mutex send_mutex;
  std::string failure;  // set once the stream is poisoned; reads throw it from then on

  Impl(std::string w, std::size_t max_message) : where(std::move(w)), decoder(max_message) {}

  void connect(const std::string& host, std::uint16_t port, std::chrono::milliseconds timeout) {
    std::error_code ec;
    asio::ip::tcp::resolver resolver(io);
    const auto endpoints = resolver.resolve(host, std::to_string(port), ec);
    if (ec) throw IoError(where + ": resolve: " + ec.message());
    bool done = false;
    asio::async_connect(socket, endpoints, [&](std::error_code e, const asio::ip::tcp::endpoint&) {
      ec = e;
      done = true;
    });
    io.run_for(timeout);
    if (!done) {
      socket.close(ec);  // cancels the attempt
      io.restart();
      io.run();
      throw IoError(where + ": connect: no answer within " + std::to_string(timeout.count()) +
                    " ms");
    }
    if (ec) throw IoError(where + ": connect: " + ec.message());
    socket.set_option(asio::ip::tcp::no_delay(true), ec);
  }

  [[noreturn]] void poison(const std::string& message) {
    failure = message;
    std::error_code ec;
    socket.shutdown(asio::ip::tcp::socket::shutdown_both, ec);
    throw ProtocolError(message);
  }

  // Waits until the socket is readable or the deadline passes; false on the deadline.
  bool wait_readable(std::chrono::steady_clock::time_point deadline) {
    for (;;) {
      const auto left = deadline - std::chrono::steady_clock::now();
      if (left <= std::chrono::steady_clock::duration::zero()) return false;
      const auto ms = std::chrono::ceil<std::chrono::milliseconds>(left).count();
      pollfd p{socket.native_handle(), POLLIN, 0};
      const int r = ::poll(&p, 1, static_cast<int>(std::min<long long>(ms, INT_MAX)));
      if (r > 0) return true;
      if (r < 0 && errno != EINTR) throw IoError(errno_message(where + ": receive: poll", errno));
    }
  }

  void read_some() {
    std::error_code ec;
    const std::size_t n = socket.read_some(asio::buffer(chunk), ec);
    if (ec == asio::error::eof) throw IoError(where + ": receive: connection closed by the peer");
    if (ec) throw IoError(where + ": receive: " + ec.message());
    decoder.feed(std::span<const char>(chunk.data(), n));
  }
};

FramedClient::FramedClient(std::string label, const std::string& host, std::uint16_t port,
                           std::chrono::milliseconds timeout, std::size_t max_message)
    : impl_(std::make_unique<Impl>(std::move(label) + " " + host + ":" + std::to_string(port),
                                   max_message)) {
  impl_->connect(host, port, timeout);
}

FramedClient::~FramedClient() = default;

const std::string& FramedClient::where() const noexcept {
  return impl_->where;
}

void FramedClient::send(std::string_view payload) {
  std::string frame;
  append_frame(frame, payload);
  const std::lock_guard lock(impl_->send_mutex);
  std::error_code ec;
  asio::write(impl_->socket, asio::buffer(frame), ec);
  if (ec) throw IoError(impl_->where + ": send: " + ec.message());
}

void FramedClient::send(const google::protobuf::MessageLite& message) {
  send(std::string_view(message.SerializeAsString()));
}

FramedClient::Read FramedClient::read_frame(std::string_view& payload,
                                            std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (!impl_->failure.empty()) throw ProtocolError(impl_->failure);
    switch (impl_->decoder.next(payload)) {
      case FrameDecoder::Status::kFrame:
        return Read::kMessage;
      case FrameDecoder::Status::kTooLarge:
        impl_->poison(impl_->where + ": frame longer than " +
                      std::to_string(impl_->decoder.max_frame()) + " bytes");
      case FrameDecoder::Status::kBadLength:
        impl_->poison(impl_->where + ": bad frame length varint");
      case FrameDecoder::Status::kSkipped:  // the client never skips (skip() is not called)
        break;
      case FrameDecoder::Status::kNeedMore:
        break;
    }
    if (!impl_->wait_readable(deadline)) return Read::kTimeout;
    impl_->read_some();
  }
}

FramedClient::Read FramedClient::read(google::protobuf::MessageLite& message,
                                      std::chrono::milliseconds timeout) {
  std::string_view payload;
  const Read r = read_frame(payload, timeout);
  if (r != Read::kMessage) return r;
  return message.ParseFromArray(payload.data(), static_cast<int>(payload.size())) ? Read::kMessage
                                                                                  : Read::kUnparsed;
}

void FramedClient::shutdown() noexcept {
  std::error_code ec;
  impl_->socket.shutdown(asio::ip::tcp::socket::shutdown_both, ec);
}

}  // namespace armlab::io
