#include "armlab/controller/command_server.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "armlab/proto/wire_check.hpp"
#include "command_server_impl.hpp"

namespace armlab::controller {

namespace pb = armlab::controller::v1;
using Clock = std::chrono::steady_clock;

namespace {

constexpr std::chrono::microseconds kTick{1000};
// In lockstep the clock waits for what the server forwards: a shorter tick.
constexpr auto kSimulatedTick = std::chrono::microseconds(200);

}  // namespace

void CommandServer::Impl::on_frame(io::FramedSession& s, std::string_view payload) {
  const auto it = clients.find(static_cast<std::uint32_t>(s.id()));
  if (it == clients.end()) return;
  io::SimClock* counted = it->second.lockstep;
  auto* m = google::protobuf::Arena::CreateMessage<pb::ClientMessage>(&parse_arena);
  // lengths_fit first: protobuf would reserve a declared length before it finds it missing.
  if (!proto::lengths_fit(*pb::ClientMessage::descriptor(), payload) ||
      !m->ParseFromArray(payload.data(), static_cast<int>(payload.size()))) {
    ++malformed;
    if (!it->second.hello) pool.mark(it->second.id);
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

void CommandServer::Impl::on_oversized(io::FramedSession& s, std::uint64_t length,
                                       std::string_view head) {
  const auto it = clients.find(static_cast<std::uint32_t>(s.id()));
  if (it == clients.end()) return;
  ++malformed;
  if (!it->second.hello) pool.mark(it->second.id);
  if (lock.held_by(it->second.id)) loop.client_seen(now(), true);
  ack(it->second, leading_sequence(head), false, pb::INVALID_ARGUMENT,
      oversized_error(length, server_limits.max_message));
  if (it->second.lockstep != nullptr) it->second.lockstep->handled();
}

void CommandServer::Impl::on_message(Client& c, const pb::ClientMessage& m) {
  if (lock.held_by(c.id)) loop.client_seen(now(), true);
  if (m.command_case() == pb::ClientMessage::kHello) {
    on_hello(c, m.sequence(), m.hello());
    return;
  }
  if (m.command_case() == pb::ClientMessage::kAuthenticate) {
    on_authenticate(c, m.sequence(), m.authenticate());
    return;
  }
  if (m.command_case() == pb::ClientMessage::kEmergencyStop && (c.hello || loopback)) {
    // Anyone connected may stop the arm: on loopback even before its Hello.
    forward(c, m.sequence(), decode_command(config, m).command, false);
    return;
  }
  if (!c.hello) {
    pool.mark(c.id);  // a command before Hello: the first to give way
    if (c.nonce.empty())
      ack(c, m.sequence(), false, pb::NO_HELLO, "send Hello first");
    else
      ack(c, m.sequence(), false, pb::UNAUTHENTICATED,
          "authenticate first: answer the Challenge with Authenticate");
    return;
  }
  if (c.reserved && !server::reserved_may(m)) {
    ack(c, m.sequence(), false, pb::NOT_ALLOWED, reserved_text());
    return;
  }
  if (!on_unlocked(c, m)) on_command(c, m);
}

bool CommandServer::Impl::on_unlocked(Client& c, const pb::ClientMessage& m) {
  const std::uint64_t seq = m.sequence();
  switch (m.command_case()) {
    case pb::ClientMessage::kHeartbeat:
      if (m.heartbeat().state_stamp_ns() > 0) c.read_stamp_ns = m.heartbeat().state_stamp_ns();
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
    case pb::ClientMessage::kResetEmergencyStop:
      // The commander's, or anyone's when nobody commands (the one stopped may have gone).
      if (lock.holder() != 0 && !lock.held_by(c.id)) {
        ack(c, seq, false, pb::LOCKED,
            "resetting the emergency stop needs the command lock, held by '" + commander_name() +
                "'");
        return true;
      }
      forward(c, seq, decode_command(config, m).command, false);
      return true;
    default:
      return false;
  }
}

void CommandServer::Impl::on_command(Client& c, const pb::ClientMessage& m) {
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

void CommandServer::Impl::forward(const Client& c, std::uint64_t seq, Command command,
                                  bool with_trajectory) {
  command.sequence = seq;
  command.session = c.id;
  if (command.kind == Command::Kind::kEmergencyStop && !loop.latest().state.estop_latched) {
    estop_reason = "emergency stop from " +
                   (c.hello ? "'" + c.name + "' (session " + std::to_string(c.id) + ")"
                            : "session " + std::to_string(c.id) + " before its Hello");
  }
  if (!loop.send(command, with_trajectory, sim != nullptr ? now() : c.session->last_read()))
    ack(c, seq, false, pb::NOT_ALLOWED, "busy: the command queue is full");
}

void CommandServer::Impl::stream(const LoopState& st) {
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
      status = &encoder.controller_status(st, commander_name(), estop_reason);
    }
    c.send(*joint_state);
    c.sent_stamp_ns = st.state.stamp_ns;
    c.send(*status);
    c.next_stream = std::max(c.next_stream + stream_step(c), now);
  }
}

void CommandServer::Impl::post_stream_deadline() {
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

void CommandServer::Impl::on_tick() {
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
  watch_sessions();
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

CommandServer::CommandServer(const ArmConfig& config, ControlLoop& loop, const std::string& host,
                             std::uint16_t port, ServerLimits limits, std::string token)
    : impl_(std::make_unique<Impl>(config, loop, host, port, limits, std::move(token))) {
  // The message's descriptor built here, before the server's thread: lengths_fit reads it
  // there, and protobuf builds its descriptor pool lazily on first use.
  (void)pb::ClientMessage::descriptor();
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

std::uint64_t CommandServer::evicted_sessions() const noexcept {
  return impl_->evictions.load();
}

std::uint64_t CommandServer::lock_losses() const noexcept {
  return impl_->lock_losses.load();
}

}  // namespace armlab::controller
