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
    case CloseReason::kHandshake:
      return "no handshake in time";
  }
  return "?";
}

// ---- FramedSession ---------------------------------------------------------------------------

namespace {

// Emptied write buffers kept for reuse: enough for a few messages in flight, none that a
// rare large message grew.
constexpr std::size_t kSpareBuffers = 8;
constexpr std::size_t kSpareCapacity = 64U << 10;  // [bytes]

}  // namespace

FramedSession::FramedSession(asio::ip::tcp::socket socket, std::uint64_t id,
                             const SessionLimits& limits, const SessionHandlers& handlers,
                             SessionCounters& counters)
    : socket_(std::move(socket)),
      idle_timer_(socket_.get_executor()),
      handshake_timer_(socket_.get_executor()),
      id_(id),
      limits_(limits),
      handlers_(handlers),
      counters_(counters),
      chunk_(limits.read_chunk == 0 ? 1 : limits.read_chunk),
      decoder_(limits.max_message),
      last_read_(Clock::now()) {
  ++counters_.open;
}

FramedSession::~FramedSession() {
  if (!closed_) --counters_.open;  // dropped unclosed, as when the server stops
}

void FramedSession::start() {
  read();
  arm_idle();
  arm_handshake();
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
  on_frames();
  if (!closed_) read();
}

void FramedSession::on_frames() {
  std::string_view payload;
  while (!closed_) {
    switch (decoder_.next(payload)) {
      case FrameDecoder::Status::kNeedMore:
        return;
      case FrameDecoder::Status::kTooLarge:
        if (handlers_.on_oversized) {
          decoder_.skip();  // reported as kSkipped once its last byte has been dropped
        } else {
          close(CloseReason::kTooLarge);
        }
        break;
      case FrameDecoder::Status::kSkipped:
        ++counters_.oversized;
        handlers_.on_oversized(*this, decoder_.oversized_length(), payload);
        break;
      case FrameDecoder::Status::kBadLength:
        close(CloseReason::kBadLength);
        break;
      case FrameDecoder::Status::kFrame:
        handlers_.on_frame(*this, payload);
        break;
    }
  }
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

void FramedSession::arm_handshake() {
  if (limits_.handshake.count() <= 0 || closed_ || ready_) return;
  handshake_timer_.expires_after(limits_.handshake);
  handshake_timer_.async_wait([self = shared_from_this()](std::error_code ec) {
    if (ec || self->closed_ || self->ready_) return;
    self->close(CloseReason::kHandshake);
  });
}

void FramedSession::ready() {
  if (ready_) return;
  ready_ = true;
  handshake_timer_.cancel();
}

std::string* FramedSession::tail(std::size_t n) {
  if (closed_) return nullptr;
  if (queued_ + n > limits_.max_queued) {
    close(CloseReason::kQueueFull);
    return nullptr;
  }
  queued_ += n;
  // Append to the last buffer unless it is being written or shared.
  const std::size_t first_free = writing_ ? head_ + 1 : head_;
  if (queue_.size() > first_free && queue_.back().owned) return queue_.back().owned.get();
  Out& out = queue_.emplace_back();
  if (spare_.empty()) {
    out.owned = std::make_unique<std::string>();
  } else {
    out.owned = std::move(spare_.back());
    spare_.pop_back();
  }
  return out.owned.get();
}

void FramedSession::send(std::string_view payload) {
  std::string* b = tail(frame_header_size(payload.size()) + payload.size());
  if (b == nullptr) return;
  append_frame(*b, payload);
  if (!writing_) write_next();
}

void FramedSession::send(const google::protobuf::MessageLite& message) {
  const std::size_t size = message.ByteSizeLong();
  std::string* b = tail(frame_header_size(size) + size);
  if (b == nullptr) return;
  append_frame_header(*b, size);
  const std::size_t at = b->size();
  b->resize(at + size);
  message.SerializeWithCachedSizesToArray(reinterpret_cast<std::uint8_t*>(b->data() + at));
  if (!writing_) write_next();
}

void FramedSession::send_framed(std::shared_ptr<const std::string> framed) {
  if (closed_ || !framed) return;
  if (queued_ + framed->size() > limits_.max_queued) {
    close(CloseReason::kQueueFull);
    return;
  }
  queued_ += framed->size();
  queue_.push_back(Out{nullptr, std::move(framed)});
  if (!writing_) write_next();
}

void FramedSession::release_front() {
  Out& done = queue_[head_];
  queued_ -= done.bytes().size();
  done.shared.reset();
  if (done.owned && spare_.size() < kSpareBuffers && done.owned->capacity() <= kSpareCapacity) {
    done.owned->clear();
    spare_.push_back(std::move(done.owned));
  }
  done.owned.reset();
  if (++head_ == queue_.size()) {
    queue_.clear();  // capacity kept
    head_ = 0;
  }
}

void FramedSession::write_next() {
  if (closed_) return;
  if (head_ == queue_.size()) {
    writing_ = false;
    if (handlers_.on_drained) handlers_.on_drained(*this);
    return;
  }
  writing_ = true;
  asio::async_write(socket_, asio::buffer(queue_[head_].bytes()),
                    [self = shared_from_this()](std::error_code ec, std::size_t) {
                      if (self->closed_) return;
                      if (ec) {
                        self->close(CloseReason::kSocketError);
                        return;
                      }
                      self->release_front();
                      self->write_next();
                    });
}

void FramedSession::close(CloseReason reason) {
  if (closed_) return;
  closed_ = true;
  ++counters_.closes[static_cast<std::size_t>(reason)];
  --counters_.open;
  std::error_code ec;
  idle_timer_.cancel();
  handshake_timer_.cancel();
  socket_.shutdown(asio::ip::tcp::socket::shutdown_both, ec);
  socket_.close(ec);
  queue_.clear();
  head_ = 0;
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
  return counters_.closes[static_cast<std::size_t>(reason)].load();
}

std::uint64_t FramedServer::bad_frames() const noexcept {
  return closes(CloseReason::kTooLarge) + closes(CloseReason::kBadLength) + oversized();
}

std::uint64_t FramedServer::oversized() const noexcept {
  return counters_.oversized.load();
}

std::uint64_t FramedServer::refused() const noexcept {
  return counters_.refused.load();
}

std::size_t FramedServer::open_sessions() const noexcept {
  return counters_.open.load();
}

void FramedServer::accept() {
  acceptor_.async_accept([this](std::error_code ec, asio::ip::tcp::socket socket) {
    if (ec == asio::error::operation_aborted) return;
    if (!ec && limits_.max_sessions > 0 && counters_.open.load() >= limits_.max_sessions) {
      std::error_code ignored;
      socket.close(ignored);
      const std::uint64_t refused = ++counters_.refused;
      if (handlers_.on_refused) handlers_.on_refused(refused);
    } else if (!ec) {
      std::error_code opt;
      socket.set_option(asio::ip::tcp::no_delay(true), opt);
      auto s = std::make_shared<FramedSession>(std::move(socket), next_id_++, limits_, handlers_,
                                               counters_);
      if (handlers_.on_open) handlers_.on_open(s);
      s->start();
    }
    accept();  // an error (e.g. out of file descriptors) does not end the server
  });
}

}  // namespace armlab::io
