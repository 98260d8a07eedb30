// The command server's state and its methods (command_server.hpp's Impl), private to
// armlab::controller: the protocol and the stream are defined in command_server.cpp, the
// sessions' places, Hello, authentication and the commander's watch in
// command_server_sessions.cpp. Used on the server's thread only.
#pragma once

#include <google/protobuf/arena.h>

#include <array>
#include <atomic>
#include <map>
#include <memory>
#include <string>

#include "armlab/common/endpoint.hpp"
#include "armlab/common/error.hpp"
#include "armlab/controller/command_codec.hpp"
#include "armlab/controller/command_lock.hpp"
#include "armlab/controller/command_server.hpp"
#include "armlab/controller/session_pool.hpp"
#include "armlab/controller/state_stream.hpp"
#include "armlab/io/framed_server.hpp"
#include "armlab/io/sim_clock.hpp"
#include "controller.pb.h"
#include "server_session.hpp"

namespace armlab::controller {

struct CommandServer::Impl {
  using Clock = std::chrono::steady_clock;
  using Client = server::Client;

  const ArmConfig& config;
  ControlLoop& loop;
  ServerLimits server_limits;
  std::string token;        // clients must prove it (auth.hpp); empty: none required
  io::FramedServer server;  // first: destroyed after everything that holds its sessions
  asio::steady_timer tick{server.context()};
  std::map<std::uint32_t, Client> clients;  // by session id
  CommandLock lock;                         // the commander's session
  SessionPool pool;                         // every session's place
  bool loopback;                            // listening on a loopback address
  std::string estop_reason;                 // who sent the emergency stop that latched
  std::uint64_t malformed = 0;
  std::atomic<std::uint64_t> hello_timeouts{0};
  std::atomic<std::uint64_t> evictions{0};
  std::atomic<std::uint64_t> lock_losses{0};
  JointLimits limits;
  double dt;
  JointVector commanded{};          // [rad] the loop's last commanded positions
  StateStream encoder;              // the state as messages, reused
  v1::ServerMessage ack_message;    // reused for every Ack
  v1::ServerMessage event_message;  // reused for every TrajectoryStatus
  std::unique_ptr<std::array<char, server::kParseBlock>> parse_block =
      std::make_unique<std::array<char, server::kParseBlock>>();
  google::protobuf::Arena parse_arena{arena_options()};
  server::RateLimitedLog log;
  // Lockstep: the shared clock, and the slot the stream's deadlines are posted on.
  io::SimClock* sim = nullptr;
  int stream_slot = -1;
  std::int64_t posted_wake = 0;

  Impl(const ArmConfig& c, ControlLoop& l, const std::string& host, std::uint16_t port,
       const ServerLimits& sl, std::string t)
      : config(c),
        loop(l),
        server_limits(sl),
        token(std::move(t)),
        server(host, port, server::session_limits(sl), handlers(), "listen on"),
        pool(server::pool_limits(sl)),
        loopback(is_loopback(host)),
        limits(JointLimits::from(c)),
        dt(1.0 / c.controller.rate),
        encoder(c) {
    if (auto* simulated = dynamic_cast<SimulatedClock*>(&loop.clock())) {
      sim = &simulated->shared();
      stream_slot = sim->join("controller stream");
      if (stream_slot < 0)
        throw Error("lockstep clock " + sim->path().string() + ": no free participant slot");
    }
  }

  ~Impl() {
    if (sim != nullptr) sim->leave(stream_slot);
  }

  Clock::time_point now() { return loop.clock().now(); }

  google::protobuf::ArenaOptions arena_options() {
    google::protobuf::ArenaOptions o;
    o.initial_block = parse_block->data();
    o.initial_block_size = parse_block->size();
    return o;
  }

  void ack(const Client& c, std::uint64_t seq, bool accepted, v1::ErrorCode code,
           const std::string& message) {
    c.ack(ack_message, seq, accepted, code, message);
  }

  io::SessionHandlers handlers() {
    io::SessionHandlers h;
    h.on_open = [this](const std::shared_ptr<io::FramedSession>& s) { on_open(s); };
    h.on_frame = [this](io::FramedSession& s, std::string_view payload) { on_frame(s, payload); };
    h.on_close = [this](io::FramedSession& s, io::CloseReason reason) {
      if (reason == io::CloseReason::kBadLength) ++malformed;
      if (reason == io::CloseReason::kHandshake) {
        ++hello_timeouts;
        log.warn("command server: session {} closed: no Hello within {} ms ({} so far)", s.id(),
                 server_limits.hello_deadline.count(), hello_timeouts.load());
      }
      on_close(static_cast<std::uint32_t>(s.id()));
    };
    h.on_oversized = [this](io::FramedSession& s, std::uint64_t length, std::string_view head) {
      on_oversized(s, length, head);
    };
    h.on_refused = [this](std::uint64_t refused) {
      // The backstop beyond every place (session_limits): the pools keep it from being reached.
      log.warn(
          "command server: refused a connection: {} sessions are open, more than every place "
          "({} waiting, {} past Hello, {} reserved) ({} refused so far)",
          server.open_sessions(), server_limits.max_waiting, server_limits.max_clients,
          server_limits.reserved, refused);
    };
    return h;
  }

  // A new connection waits for its Hello, in the place of the oldest waiting one when the
  // waiting places are all taken.
  void on_open(const std::shared_ptr<io::FramedSession>& s);
  void close_session(std::uint32_t id);
  void on_frame(io::FramedSession& s, std::string_view payload);

  // Its bytes have been read past; the session goes on.
  void on_oversized(io::FramedSession& s, std::uint64_t length, std::string_view head);
  void on_close(std::uint32_t id);

  const std::string& commander_name() const {
    static const std::string kNone;
    const auto it = clients.find(lock.holder());
    return it == clients.end() ? kNone : it->second.name;
  }

  void on_message(Client& c, const v1::ClientMessage& m);
  std::string reserved_text() const;

  // The session's place past Hello; false (answered) when there is none for it.
  bool take_place(Client& c, std::uint64_t seq);
  void on_hello(Client& c, std::uint64_t seq, const v1::Hello& h);

  // The answer to the session's Challenge; its Ack answers the challenged Hello.
  void on_authenticate(Client& c, std::uint64_t seq, const v1::Authenticate& a);
  void accept_hello(Client& c, std::uint64_t seq, const v1::Hello& h);

  // What any client past Hello may send, lock or not; false when `m` is none of it.
  bool on_unlocked(Client& c, const v1::ClientMessage& m);
  void on_command(Client& c, const v1::ClientMessage& m);
  void forward(const Client& c, std::uint64_t seq, Command command, bool with_trajectory);

  // Reserved sessions past their lifetime are closed; a commander that stopped reading or
  // fell silent loses the lock (on the monotonic clock only: see the header).
  void watch_sessions();

  // JointState and ControllerStatus to every client whose stream is due, encoded once.
  void stream(const LoopState& st);

  static Clock::duration stream_step(const Client& c) {
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / c.rate));
  }

  // Lockstep: the clock stops at the next lockstep client's stream time until it is sent.
  // (Streams due have just been sent, so every deadline posted is ahead of the clock.)
  void post_stream_deadline();

  // The loop's newest state, its setpoint kept in `commanded` (where a new trajectory starts).
  const LoopState& refresh() {
    const LoopState& st = loop.latest();
    for (std::size_t j = 0; j < kMaxJoints; ++j) commanded[j] = st.state.commanded[j];
    return st;
  }

  void on_tick();
};

}  // namespace armlab::controller
