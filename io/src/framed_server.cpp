#include "armlab/io/framed_server.hpp"

#include <google/protobuf/message_lite.h>

#include "armlab/common/error.hpp"

namespace armlab::io {

const char* to_string(CloseReason reason) noexcept {
  switch (reason) {
    case CloseReason::kPeerClosed:
      return "closed by the peer";
    case CloseReason::kSocketError:
      return "socket error";
    case CloseReason::kTooLarge:
      return "frame too large";
    case CloseReason::kBadLength:
      return "bad frame length";
    case CloseReason::kIdle:
      return "idle";
    case CloseReason::kQueueFull:
      return "write queue full";
    case CloseReason::kLocal:
      return "closed by the server";
  }
  return "?";
}

// ---- FramedSession ---------------------------------------------------------------------------

FramedSession::FramedSession(asio::ip::tcp::socket socket, std::uint64_t id,
                             const SessionLimits& limits, const SessionHandlers& handlers,
                             std::atomic<std::uint64_t>* counters)
    : socket_(std::move(socket)),
      idle_timer_(socket_.get_executor()),
      id_(id),
      limits_(limits),
      handlers_(handlers),
      counters_(counters),
      chunk_(limits.read_chunk == 0 ? 1 : limits.read_chunk),
      decoder_(limits.max_message),
      last_read_(Clock::now()) {}

FramedSession::~FramedSession() = default;

void FramedSession::start() {
  read();
  arm_idle();
}

void FramedSession::read() {
  socket_.async_read_some(asio::buffer(chunk_), [self = shared_from_this()](std::error_code ec,
                                                                            std::size_t n) {
    if (self->closed_) return;
    if (ec) {
      self->close(ec == asio::error::eof ? CloseReason::kPeerClosed : CloseReason::kSocketError);
      return;
    }
    self->on_read(n);
  });
}

void FramedSession::on_read(std::size_t n) {
  last_read_ = Clock::now();
  decoder_.feed(std::span<const char>(chunk_.data(), n));
  std::string_view payload;
  while (!closed_) {
    const FrameDecoder::Status s = decoder_.next(payload);
    if (s == FrameDecoder::Status::kNeedMore) break;
    if (s == FrameDecoder::Status::kTooLarge) {
      close(CloseReason::kTooLarge);
    } else if (s == FrameDecoder::Status::kBadLength) {
      close(CloseReason::kBadLength);
    } else {
      handlers_.on_frame(*this, payload);
    }
  }
  if (!closed_) read();
}

void FramedSession::arm_idle() {
  if (limits_.idle.count() <= 0 || closed_) return;
  idle_timer_.expires_at(last_read_ + limits_.idle);
  idle_timer_.async_wait([self = shared_from_this()](std::error_code ec) {
    if (ec || self->closed_) return;
    if (FramedSession::Clock::now() - self->last_read_ >= self->limits_.idle) {
      self->close(CloseReason::kIdle);
    } else {
      self->arm_idle();  // bytes came meanwhile: wait from the last of them
    }
  });
}

void FramedSession::send(std::string_view payload) {
  if (closed_) return;
  auto framed = std::make_shared<std::string>();
  append_frame(*framed, payload);
  send_framed(std::move(framed));
}

void FramedSession::send(const google::protobuf::MessageLite& message) {
  if (closed_) return;
  send(std::string_view(message.SerializeAsString()));
}

void FramedSession::send_framed(std::shared_ptr<const std::string> framed) {
  if (closed_ || !framed) return;
  if (queued_ + framed->size() > limits_.max_queued) {
    close(CloseReason::kQueueFull);
    return;
  }
  queued_ += framed->size();
  queue_.push_back(std::move(framed));
  if (!writing_) write_next();
}

void FramedSession::write_next() {
  if (closed_) return;
  if (queue_.empty()) {
    writing_ = false;
    if (handlers_.on_drained) handlers_.on_drained(*this);
    return;
  }
  writing_ = true;
  asio::async_write(socket_, asio::buffer(*queue_.front()),
                    [self = shared_from_this()](std::error_code ec, std::size_t) {
                      if (self->closed_) return;
                      if (ec) {
                        self->close(CloseReason::kSocketError);
                        return;
                      }
                      self->queued_ -= self->queue_.front()->size();
                      self->queue_.pop_front();
                      self->write_next();
                    });
}

void FramedSession::close(CloseReason reason) {
  if (closed_) return;
  closed_ = true;
  ++counters_[static_cast<std::size_t>(reason)];
  std::error_code ec;
  idle_timer_.cancel();
  socket_.shutdown(asio::ip::tcp::socket::shutdown_both, ec);
  socket_.close(ec);
  queue_.clear();
  queued_ = 0;
  // Later, so that a handler that closes a session (or a send in a loop over sessions) never
  // sees it vanish under its feet.
  asio::post(socket_.get_executor(), [self = shared_from_this(), reason] {
    if (self->handlers_.on_close) self->handlers_.on_close(*self, reason);
  });
}

// ---- FramedServer ----------------------------------------------------------------------------

FramedServer::FramedServer(const std::string& host, std::uint16_t port, SessionLimits limits,
                           SessionHandlers handlers, const std::string& what)
    : limits_(limits), handlers_(std::move(handlers)) {
  try {
    const asio::ip::tcp::endpoint ep(asio::ip::make_address(host), port);
    acceptor_.open(ep.protocol());
    acceptor_.set_option(asio::ip::tcp::acceptor::reuse_address(true));
    acceptor_.bind(ep);
    acceptor_.listen();
    port_ = acceptor_.local_endpoint().port();
  } catch (const std::system_error& e) {
    throw IoError(what + " " + host + ":" + std::to_string(port) + ": " + e.what());
  }
}

FramedServer::~FramedServer() {
  stop();
}

void FramedServer::start() {
  if (thread_.joinable()) return;
  accept();
  thread_ = std::thread([this] {
    auto guard = asio::make_work_guard(io_);
    io_.run();
  });
}

void FramedServer::stop() {
  io_.stop();
  if (thread_.joinable()) thread_.join();
}

void FramedServer::post(std::function<void()> fn) {
  asio::post(io_, std::move(fn));
}

std::uint64_t FramedServer::closes(CloseReason reason) const noexcept {
  return counters_[static_cast<std::size_t>(reason)].load();
}

std::uint64_t FramedServer::bad_frames() const noexcept {
  return closes(CloseReason::kTooLarge) + closes(CloseReason::kBadLength);
}

void FramedServer::accept() {
  acceptor_.async_accept([this](std::error_code ec, asio::ip::tcp::socket socket) {
    if (ec == asio::error::operation_aborted) return;
    if (!ec) {
      std::error_code opt;
      socket.set_option(asio::ip::tcp::no_delay(true), opt);
      auto s = std::make_shared<FramedSession>(std::move(socket), next_id_++, limits_, handlers_,
                                               counters_.data());
      if (handlers_.on_open) handlers_.on_open(s);
      s->start();
    }
    accept();  // an error (e.g. out of file descriptors) does not end the server
  });
}

}  // namespace armlab::io
