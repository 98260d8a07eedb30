#include "armlab/controller/command_server.hpp"

#include <google/protobuf/arena.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <map>

#include "armlab/common/auth.hpp"
#include "armlab/common/error.hpp"
#include "armlab/common/text.hpp"
#include "armlab/controller/command_codec.hpp"
#include "armlab/controller/command_lock.hpp"
#include "armlab/controller/state_stream.hpp"
#include "armlab/io/framed_server.hpp"
#include "armlab/io/sim_clock.hpp"
#include "controller.pb.h"
#include "server_session.hpp"

namespace armlab::controller {

namespace pb = armlab::controller::v1;
using Clock = std::chrono::steady_clock;

namespace {

constexpr std::chrono::microseconds kTick{1000};
// In lockstep the clock waits for what the server forwards: a shorter tick.
constexpr auto kSimulatedTick = std::chrono::microseconds(200);

}  // namespace

struct CommandServer::Impl {
  using Client = server::Client;

  const ArmConfig& config;
  ControlLoop& loop;
  ServerLimits server_limits;
  std::string token;        // clients must prove it (auth.hpp); empty: none required
  io::FramedServer server;  // first: destroyed after everything that holds its sessions
  asio::steady_timer tick{server.context()};
  std::map<std::uint32_t, Client> clients;  // by session id
  CommandLock lock;                         // the commander's session
  std::uint64_t malformed = 0;
  std::atomic<std::uint64_t> hello_timeouts{0};
  JointLimits limits;
  double dt;
  JointVector commanded{};          // [rad] the loop's last commanded positions
  StateStream encoder;              // the state as messages, reused
  pb::ServerMessage ack_message;    // reused for every Ack
  pb::ServerMessage event_message;  // reused for every TrajectoryStatus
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

  void ack(const Client& c, std::uint64_t seq, bool accepted, pb::ErrorCode code,
           const std::string& message) {
    c.ack(ack_message, seq, accepted, code, message);
  }

  io::SessionHandlers handlers() {
    io::SessionHandlers h;
    h.on_open = [this](const std::shared_ptr<io::FramedSession>& s) {
      Client& c = clients[static_cast<std::uint32_t>(s->id())];
      c.session = s;
      c.id = static_cast<std::uint32_t>(s->id());
    };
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
      log.warn(
          "command server: refused a connection: {} clients are connected, the limit ({} "
          "refused so far)",
          server_limits.max_clients, refused);
    };
    return h;
  }

  void on_frame(io::FramedSession& s, std::string_view payload) {
    const auto it = clients.find(static_cast<std::uint32_t>(s.id()));
    if (it == clients.end()) return;
    io::SimClock* counted = it->second.lockstep;
    auto* m = google::protobuf::Arena::CreateMessage<pb::ClientMessage>(&parse_arena);
    if (!m->ParseFromArray(payload.data(), static_cast<int>(payload.size()))) {
      ++malformed;
      ack(it->second, 0, false, pb::INVALID_ARGUMENT,
          "malformed message: " + std::to_string(payload.size()) +
              " bytes that do not parse as ClientMessage");
    } else {
      // A lockstep Hello is counted by its sender too.
      if (counted == nullptr && m->has_hello() && m->hello().lockstep()) counted = sim;
      on_message(it->second, *m);
    }
    parse_arena.Reset();
    if (counted != nullptr) counted->handled();
  }

  // Its bytes have been read past; the session goes on.
  void on_oversized(io::FramedSession& s, std::uint64_t length, std::string_view head) {
    const auto it = clients.find(static_cast<std::uint32_t>(s.id()));
    if (it == clients.end()) return;
    ++malformed;
    if (lock.held_by(it->second.id)) loop.client_seen(now(), true);
    ack(it->second, leading_sequence(head), false, pb::INVALID_ARGUMENT,
        oversized_error(length, server_limits.max_message));
    if (it->second.lockstep != nullptr) it->second.lockstep->handled();
  }

  void on_close(std::uint32_t id) {
    if (lock.release(id)) loop.client_seen(now(), false);  // the loop stops any motion at once
    clients.erase(id);
  }

  const std::string& commander_name() const {
    static const std::string kNone;
    const auto it = clients.find(lock.holder());
    return it == clients.end() ? kNone : it->second.name;
  }

  void on_message(Client& c, const pb::ClientMessage& m) {
    if (lock.held_by(c.id)) loop.client_seen(now(), true);
    if (m.command_case() == pb::ClientMessage::kHello) {
      on_hello(c, m.sequence(), m.hello());
      return;
    }
    if (m.command_case() == pb::ClientMessage::kAuthenticate) {
      on_authenticate(c, m.sequence(), m.authenticate());
      return;
    }
    if (!c.hello) {
      if (c.nonce.empty())
        ack(c, m.sequence(), false, pb::NO_HELLO, "send Hello first");
      else
        ack(c, m.sequence(), false, pb::UNAUTHENTICATED,
            "authenticate first: answer the Challenge with Authenticate");
      return;
    }
    if (!on_unlocked(c, m)) on_command(c, m);
  }

  void on_hello(Client& c, std::uint64_t seq, const pb::Hello& h) {
    const std::string version = version_error(h.protocol_version());
    if (!version.empty()) {
      ack(c, seq, false, pb::VERSION_MISMATCH, version);
      return;
    }
    if (token.empty() || c.authenticated) {
      accept_hello(c, seq, h);
      return;
    }
    // A fresh nonce for every Hello: an answer is good for one challenge only.
    try {
      c.nonce = auth::make_nonce();
    } catch (const Error& e) {
      ack(c, seq, false, pb::UNAUTHENTICATED, e.what());
      return;
    }
    c.challenged_hello = h;
    pb::ServerMessage m;
    m.mutable_challenge()->set_sequence(seq);
    m.mutable_challenge()->set_nonce(c.nonce);
    c.send(m);
  }

  // The answer to the session's Challenge; its Ack answers the challenged Hello.
  void on_authenticate(Client& c, std::uint64_t seq, const pb::Authenticate& a) {
    if (c.nonce.empty()) {
      ack(c, seq, false, pb::UNAUTHENTICATED,
          token.empty() || c.authenticated
              ? "nothing to authenticate: no Challenge is waiting for an answer"
              : "no Challenge to answer: send Hello first");
      return;
    }
    const bool ok = auth::verify(token, c.nonce, a.proof());
    c.nonce.clear();  // one answer per challenge
    if (!ok) {
      log.warn("command server: session {} failed to authenticate", c.id);
      ack(c, seq, false, pb::UNAUTHENTICATED,
          "authentication failed: the proof does not answer this session's challenge (a wrong "
          "token, or an answer replayed from another session)");
      return;
    }
    c.authenticated = true;
    accept_hello(c, seq, c.challenged_hello);
  }

  void accept_hello(Client& c, std::uint64_t seq, const pb::Hello& h) {
    if (h.lockstep() && sim == nullptr) {
      ack(c, seq, false, pb::INVALID_ARGUMENT,
          "Hello asks for lockstep, but this controller runs on the monotonic clock (start it "
          "with --lockstep PATH, the clock armlab-hil --lockstep made)");
      return;
    }
    const auto now = this->now();
    c.hello = true;
    c.session->ready();  // the Hello deadline no longer applies
    c.name = h.client_name().empty() ? "session " + std::to_string(c.id) : h.client_name();
    // A commander saying Hello again as an observer gives the lock up.
    if (!h.command() && lock.release(c.id)) loop.client_seen(now, false);
    if (h.command()) {
      if (!lock.claim(c.id)) {
        ack(c, seq, false, pb::LOCKED, CommandLock::held(commander_name()));
        return;
      }
      loop.client_seen(now, true);
    }
    if (h.lockstep()) {
      c.lockstep = sim;     // counted from this Ack on
      c.next_stream = now;  // its stream from the Hello's time on, every period
    }
    ack(c, seq, true, pb::OK, h.command() ? "commanding" : "observing");
  }

  // What any client past Hello may send, lock or not; false when `m` is none of it.
  bool on_unlocked(Client& c, const pb::ClientMessage& m) {
    const std::uint64_t seq = m.sequence();
    switch (m.command_case()) {
      case pb::ClientMessage::kHeartbeat:
        ack(c, seq, true, pb::OK, "");
        return true;
      case pb::ClientMessage::kSetStreamRate: {
        const double r = m.set_stream_rate().rate();
        const std::string error = stream_rate_error(r);
        if (!error.empty()) {
          ack(c, seq, false, pb::INVALID_ARGUMENT, error);
          return true;
        }
        c.rate = r;
        ack(c, seq, true, pb::OK, "");
        return true;
      }
      case pb::ClientMessage::kEmergencyStop:  // anyone connected may stop the arm
        forward(c, seq, decode_command(config, m).command, false);
        return true;
      default:
        return false;
    }
  }

  void on_command(Client& c, const pb::ClientMessage& m) {
    const std::uint64_t seq = m.sequence();
    if (!lock.held_by(c.id)) {
      ack(c, seq, false, pb::LOCKED, lock.refusal(commander_name()));
      return;
    }
    if (m.command_case() == pb::ClientMessage::kTrajectory) {
      Trajectory* slot = loop.prepare_trajectory();
      if (slot == nullptr) {
        ack(c, seq, false, pb::NOT_ALLOWED, "busy: the previous trajectory has not been taken yet");
        return;
      }
      (void)refresh();  // the trajectory starts from the loop's newest setpoint
      const std::string error =
          decode_trajectory(config, limits, dt, m.trajectory(), commanded, *slot);
      if (!error.empty()) {
        ack(c, seq, false, pb::INVALID_ARGUMENT, error);
        return;
      }
      Command t;
      t.kind = Command::Kind::kTrajectory;
      forward(c, seq, t, true);
      return;
    }
    const DecodedCommand d = decode_command(config, m);
    if (!d.ok()) {
      ack(c, seq, false, pb::INVALID_ARGUMENT, d.error);
      return;
    }
    forward(c, seq, d.command, false);
  }

  void forward(const Client& c, std::uint64_t seq, Command command, bool with_trajectory) {
    command.sequence = seq;
    command.session = c.id;
    if (!loop.send(command, with_trajectory, sim != nullptr ? now() : c.session->last_read()))
      ack(c, seq, false, pb::NOT_ALLOWED, "busy: the command queue is full");
  }

  // JointState and ControllerStatus to every client whose stream is due, encoded once.
  void stream(const LoopState& st) {
    const auto now = this->now();
    const pb::ServerMessage* joint_state = nullptr;
    const pb::ServerMessage* status = nullptr;
    for (auto& [id, c] : clients) {
      if (!c.hello || now < c.next_stream) continue;
      if (st.published == 0) {
        // Nothing true to say before the loop's first cycle. In lockstep the stream keeps its
        // times (every period from the Hello), so that each run samples the same cycles.
        if (c.lockstep != nullptr) c.next_stream += stream_step(c);
        continue;
      }
      if (joint_state == nullptr) {
        joint_state = &encoder.joint_state(st);
        status = &encoder.controller_status(st, commander_name());
      }
      c.send(*joint_state);
      c.send(*status);
      c.next_stream = std::max(c.next_stream + stream_step(c), now);
    }
  }

  static Clock::duration stream_step(const Client& c) {
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / c.rate));
  }

  // Lockstep: the clock stops at the next lockstep client's stream time until it is sent.
  // (Streams due have just been sent, so every deadline posted is ahead of the clock.)
  void post_stream_deadline() {
    std::int64_t wake = io::SimClock::kNoDeadline;
    for (const auto& [id, c] : clients) {
      if (c.hello && c.lockstep != nullptr)
        wake = std::min(wake, SimulatedClock::to_ns(c.next_stream));
    }
    // A nanosecond after the loop's cycle due at the same time: the stream then always
    // carries that cycle's state, never the one before it.
    if (wake != io::SimClock::kNoDeadline) ++wake;
    if (sim->busy(stream_slot) || wake != posted_wake) {
      (void)sim->post(stream_slot, wake);
      posted_wake = wake;
    }
  }

  // The loop's newest state, its setpoint kept in `commanded` (where a new trajectory starts).
  const LoopState& refresh() {
    const LoopState& st = loop.latest();
    for (std::size_t j = 0; j < kMaxJoints; ++j) commanded[j] = st.state.commanded[j];
    return st;
  }

  void on_tick() {
    const LoopState& st = refresh();
    CommandResult r;
    while (loop.pop_result(r)) {
      if (sim != nullptr) sim->handled();  // the loop counted it (LoopClock::handed_over)
      const auto it = clients.find(r.session);
      if (it == clients.end()) continue;
      ack(it->second, r.sequence, r.code == CommandResult::Code::kOk,
          static_cast<pb::ErrorCode>(result_code(r.code)), result_message(config, r));
    }
    TrajectoryEvent e;
    while (loop.pop_event(e)) {
      if (sim != nullptr) sim->handled();
      fill_trajectory_status(config, e, *event_message.mutable_trajectory_status());
      for (auto& [id, c] : clients) {
        if (c.hello) c.send(event_message);
      }
    }
    if (sim == nullptr) {
      stream(st);
    } else {
      // Lockstep: only while the clock waits for this slot (its time has come), so that the
      // state sent is the one of the cycle due with it, never one the clock has moved past.
      if (sim->busy(stream_slot)) stream(loop.latest());
      post_stream_deadline();
    }
    tick.expires_after(sim != nullptr ? kSimulatedTick : kTick);
    tick.async_wait([this](std::error_code ec) {
      if (!ec) on_tick();
    });
  }
};

CommandServer::CommandServer(const ArmConfig& config, ControlLoop& loop, const std::string& host,
                             std::uint16_t port, ServerLimits limits, std::string token)
    : impl_(std::make_unique<Impl>(config, loop, host, port, limits, std::move(token))) {
  impl_->server.post([this] { impl_->on_tick(); });
  impl_->server.start();
}

CommandServer::~CommandServer() {
  stop();
}

void CommandServer::stop() {
  impl_->server.stop();
}

std::uint16_t CommandServer::port() const noexcept {
  return impl_->server.port();
}

std::uint64_t CommandServer::refused_connections() const noexcept {
  return impl_->server.refused();
}

std::uint64_t CommandServer::hello_timeouts() const noexcept {
  return impl_->hello_timeouts.load();
}

std::uint64_t CommandServer::oversized_messages() const noexcept {
  return impl_->server.oversized();
}

}  // namespace armlab::controller
