// Length-delimited messages over TCP, server side (ASIO, one I/O thread): the framing of
// armlab/common/framing.hpp (varint length + payload) on every accepted connection.
//
// Each session reads into a fixed chunk and feeds a FrameDecoder, so its buffer grows only
// as bytes arrive, never to a length a peer merely announces. A frame longer than the
// server's cap is read past (its bytes dropped as they arrive) and reported when the server
// has an on_oversized handler, else it closes the session; a broken length varint closes it
// (the format cannot resynchronise); both are counted. A peer that sends nothing for the idle
// deadline is closed, and so is one whose session is not marked ready() within the handshake
// deadline; connections beyond max_sessions are closed at once and counted. Output goes
// through a write queue (one async write at a time, in order) whose unsent bytes are capped: a
// peer that stops reading is closed rather than hoarded for. The queue's buffers are kept and
// reused, so a steady stream of send()s allocates nothing once they have grown to size.
//
// Threads: every FramedSession method and every handler runs on the server's I/O thread;
// other threads reach it through FramedServer::post. A session must not outlive its server:
// declare the server before any member that holds sessions, so that it is destroyed last.
#pragma once

#include <array>
#include <asio.hpp>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "armlab/common/framing.hpp"

namespace google::protobuf {
class MessageLite;
}  // namespace google::protobuf

namespace armlab::io {

struct SessionLimits {
  std::size_t max_message = 1U << 20;  // [bytes] longest payload a peer may send
  std::size_t max_queued = 4U << 20;   // [bytes] unsent output beyond which the session closes
  std::chrono::milliseconds idle{0};   // a peer silent this long is closed; 0 = no deadline
  std::size_t read_chunk = 16384;      // [bytes] read at a time
  std::size_t max_sessions = 0;        // open sessions; a connection beyond is closed; 0 = no cap
  // A session not marked ready() this long after its accept is closed; 0 = no deadline.
  std::chrono::milliseconds handshake{0};
};

enum class CloseReason : std::uint8_t {
  kPeerClosed,   // end of stream
  kSocketError,  // a read or write failed
  kTooLarge,     // a frame longer than SessionLimits::max_message
  kBadLength,    // a length varint that does not end within 10 bytes
  kIdle,         // nothing received for SessionLimits::idle
  kQueueFull,    // more than SessionLimits::max_queued bytes unsent
  kLocal,        // closed by the server (FramedSession::close, or the server stopping)
  kHandshake,    // not ready() within SessionLimits::handshake
};
inline constexpr std::size_t kCloseReasons = 8;
[[nodiscard]] const char* to_string(CloseReason reason) noexcept;

class FramedSession;

struct SessionHandlers {
  // A session was accepted (optional); it reads from now on.
  std::function<void(const std::shared_ptr<FramedSession>&)> on_open;
  // One complete payload; the view is valid during the call only.
  std::function<void(FramedSession&, std::string_view payload)> on_frame;
  // The session closed (optional). Called once, later on the I/O thread, never from inside
  // another handler, so it may drop the server's references to the session.
  std::function<void(FramedSession&, CloseReason)> on_close;
  // The write queue emptied (optional).
  std::function<void(FramedSession&)> on_drained;
  // A frame longer than SessionLimits::max_message (optional). With this handler the session
  // reads past the frame, dropping its bytes as they arrive, and calls it once the last has
  // gone with the announced length and the frame's first bytes (up to 32); without it the
  // session closes (kTooLarge).
  std::function<void(FramedSession&, std::uint64_t length, std::string_view head)> on_oversized;
  // A connection closed at once because SessionLimits::max_sessions were open (optional):
  // how many so far.
  std::function<void(std::uint64_t refused)> on_refused;
};

// What the server counts, shared with its sessions (I/O thread; read from any thread).
struct SessionCounters {
  std::array<std::atomic<std::uint64_t>, kCloseReasons> closes{};
  std::atomic<std::uint64_t> oversized{0};  // frames read past (on_oversized)
  std::atomic<std::uint64_t> refused{0};    // connections beyond max_sessions
  std::atomic<std::size_t> open{0};         // sessions accepted and not closed
};

class FramedSession : public std::enable_shared_from_this<FramedSession> {
 public:
  using Clock = std::chrono::steady_clock;

  FramedSession(asio::ip::tcp::socket socket, std::uint64_t id, const SessionLimits& limits,
                const SessionHandlers& handlers, SessionCounters& counters);
  ~FramedSession();
  FramedSession(const FramedSession&) = delete;
  FramedSession& operator=(const FramedSession&) = delete;

  [[nodiscard]] std::uint64_t id() const noexcept { return id_; }
  [[nodiscard]] bool closed() const noexcept { return closed_; }
  [[nodiscard]] std::size_t queued_bytes() const noexcept { return queued_; }
  // When the last bytes arrived (the session's start before any).
  [[nodiscard]] Clock::time_point last_read() const noexcept { return last_read_; }

  // Frames and queues a payload (nothing happens once closed): into a reused buffer, without
  // allocating once the queue's buffers have grown to size.
  void send(std::string_view payload);
  void send(const google::protobuf::MessageLite& message);
  // Queues bytes already framed (append_frame), shared between sessions without a copy.
  void send_framed(std::shared_ptr<const std::string> framed);
  void close(CloseReason reason = CloseReason::kLocal);
  // The peer has completed the protocol's handshake: the handshake deadline no longer applies.
  void ready();

  void start();  // by FramedServer

 private:
  // One queued write: bytes framed here (a reused buffer) or shared between sessions.
  struct Out {
    std::unique_ptr<std::string> owned;
    std::shared_ptr<const std::string> shared;
    [[nodiscard]] const std::string& bytes() const { return shared ? *shared : *owned; }
  };

  void read();
  void on_read(std::size_t n);
  void on_frames();
  void write_next();
  void arm_idle();
  void arm_handshake();
  // The buffer to append the next `n` framed bytes to, or nullptr when the queue is full
  // (the session is then closed).
  std::string* tail(std::size_t n);
  void release_front();

  asio::ip::tcp::socket socket_;
  asio::steady_timer idle_timer_;
  asio::steady_timer handshake_timer_;
  std::uint64_t id_;
  SessionLimits limits_;
  const SessionHandlers& handlers_;
  SessionCounters& counters_;  // the server's
  std::vector<char> chunk_;
  FrameDecoder decoder_;
  std::vector<Out> queue_;  // [head_, end) unsent; queue_[head_] is being written while writing_
  std::size_t head_ = 0;
  std::vector<std::unique_ptr<std::string>> spare_;  // emptied buffers, kept for reuse
  std::size_t queued_ = 0;
  bool writing_ = false;
  bool closed_ = false;
  bool ready_ = false;
  Clock::time_point last_read_;
};

class FramedServer {
 public:
  // Listens on host:port (0 picks a free port); throws IoError("<what> host:port: reason").
  // Nothing is accepted before start().
  FramedServer(const std::string& host, std::uint16_t port, SessionLimits limits,
               SessionHandlers handlers, const std::string& what);
  ~FramedServer();
  FramedServer(const FramedServer&) = delete;
  FramedServer& operator=(const FramedServer&) = delete;

  // Accepts sessions and runs the I/O thread.
  void start();
  // Stops the I/O thread (handlers no longer run); idempotent.
  void stop();

  [[nodiscard]] std::uint16_t port() const noexcept { return port_; }
  // For timers of the server's own on the I/O thread.
  [[nodiscard]] asio::io_context& context() noexcept { return io_; }
  // Runs `fn` on the I/O thread (from any thread).
  void post(std::function<void()> fn);

  // Sessions closed for `reason` so far (any thread).
  [[nodiscard]] std::uint64_t closes(CloseReason reason) const noexcept;
  // Frames that closed a session (too large or with a bad length) or were read past.
  [[nodiscard]] std::uint64_t bad_frames() const noexcept;
  // Frames over the cap read past (on_oversized) so far (any thread).
  [[nodiscard]] std::uint64_t oversized() const noexcept;
  // Connections closed at once because max_sessions were open, so far (any thread).
  [[nodiscard]] std::uint64_t refused() const noexcept;
  // Sessions open now (any thread).
  [[nodiscard]] std::size_t open_sessions() const noexcept;

 private:
  void accept();

  asio::io_context io_;
  asio::ip::tcp::acceptor acceptor_{io_};
  SessionLimits limits_;
  SessionHandlers handlers_;
  std::uint16_t port_ = 0;
  std::uint64_t next_id_ = 1;
  SessionCounters counters_;
  std::thread thread_;
};

}  // namespace armlab::io
