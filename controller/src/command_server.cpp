#include "armlab/controller/command_server.hpp"

#include <algorithm>
#include <map>

#include "armlab/controller/command_codec.hpp"
#include "armlab/io/framed_server.hpp"
#include "controller.pb.h"

namespace armlab::controller {

namespace pb = armlab::controller::v1;
using Clock = std::chrono::steady_clock;

namespace {

constexpr auto kTick = std::chrono::milliseconds(1);

io::SessionLimits session_limits() {
  io::SessionLimits l;
  l.max_message = 4U << 20;  // a trajectory of kMaxWaypoints is far smaller
  // A client that stops reading does not make the controller hoard its stream.
  l.max_queued = 512U << 10;
  // No idle deadline: observers may listen without a word; a silent commander meets the
  // loop's watchdog instead.
  l.idle = std::chrono::milliseconds(0);
  return l;
}

}  // namespace

struct CommandServer::Impl {
  // One client's protocol state beside its framed session.
  struct Client {
    std::shared_ptr<io::FramedSession> session;
    std::uint32_t id = 0;
    bool hello = false;
    std::string name;
    double rate = 50;  // [Hz]
    Clock::time_point next_stream{};

    void send(const pb::ServerMessage& m) const { session->send(m); }
    void ack(std::uint64_t seq, bool accepted, pb::ErrorCode code,
             const std::string& message) const {
      pb::ServerMessage m;
      pb::Ack* a = m.mutable_ack();
      a->set_sequence(seq);
      a->set_accepted(accepted);
      a->set_code(code);
      a->set_message(message);
      send(m);
    }
  };

  const ArmConfig& config;
  ControlLoop& loop;
  io::FramedServer server;  // first: destroyed after everything that holds its sessions
  asio::steady_timer tick{server.context()};
  std::map<std::uint32_t, Client> clients;  // by session id
  std::uint32_t commander = 0;
  std::uint64_t malformed = 0;
  JointLimits limits;
  double dt;
  JointVector commanded{};  // [rad] the loop's last commanded positions

  Impl(const ArmConfig& c, ControlLoop& l, const std::string& host, std::uint16_t port)
      : config(c),
        loop(l),
        server(host, port, session_limits(), handlers(), "listen on"),
        limits(JointLimits::from(c)),
        dt(1.0 / c.controller.rate) {}

  io::SessionHandlers handlers() {
    io::SessionHandlers h;
    h.on_open = [this](const std::shared_ptr<io::FramedSession>& s) {
      Client& c = clients[static_cast<std::uint32_t>(s->id())];
      c.session = s;
      c.id = static_cast<std::uint32_t>(s->id());
    };
    h.on_frame = [this](io::FramedSession& s, std::string_view payload) { on_frame(s, payload); };
    h.on_close = [this](io::FramedSession& s, io::CloseReason reason) {
      if (reason == io::CloseReason::kTooLarge || reason == io::CloseReason::kBadLength)
        ++malformed;
      on_close(static_cast<std::uint32_t>(s.id()));
    };
    return h;
  }

  void on_frame(io::FramedSession& s, std::string_view payload) {
    const auto it = clients.find(static_cast<std::uint32_t>(s.id()));
    if (it == clients.end()) return;
    pb::ClientMessage m;
    if (!m.ParseFromArray(payload.data(), static_cast<int>(payload.size()))) {
      ++malformed;
      it->second.ack(0, false, pb::INVALID_ARGUMENT,
                     "malformed message: " + std::to_string(payload.size()) +
                         " bytes that do not parse as ClientMessage");
      return;
    }
    on_message(it->second, m);
  }

  void on_close(std::uint32_t id) {
    if (commander == id) {
      commander = 0;
      loop.client_seen(Clock::now(), false);  // the loop stops any motion at once
    }
    clients.erase(id);
  }

  std::string commander_name() const {
    const auto it = clients.find(commander);
    return it == clients.end() ? std::string() : it->second.name;
  }

  void on_message(Client& c, const pb::ClientMessage& m) {
    if (c.id == commander) loop.client_seen(Clock::now(), true);
    if (m.command_case() == pb::ClientMessage::kHello) {
      on_hello(c, m.sequence(), m.hello());
      return;
    }
    if (!c.hello) {
      c.ack(m.sequence(), false, pb::NO_HELLO, "send Hello first");
      return;
    }
    if (!on_unlocked(c, m)) on_command(c, m);
  }

  void on_hello(Client& c, std::uint64_t seq, const pb::Hello& h) {
    const auto now = Clock::now();
    const std::string version = version_error(h.protocol_version());
    if (!version.empty()) {
      c.ack(seq, false, pb::VERSION_MISMATCH, version);
      return;
    }
    c.hello = true;
    c.name = h.client_name().empty() ? "session " + std::to_string(c.id) : h.client_name();
    if (!h.command() && commander == c.id) {
      commander = 0;  // a commander saying Hello again as an observer gives the lock up
      loop.client_seen(now, false);
    }
    if (h.command()) {
      if (commander != 0 && commander != c.id) {
        c.ack(seq, false, pb::LOCKED,
              "the command lock is held by '" + commander_name() + "'; connected as an observer");
        return;
      }
      commander = c.id;
      loop.client_seen(now, true);
    }
    c.ack(seq, true, pb::OK, h.command() ? "commanding" : "observing");
  }

  // What any client past Hello may send, lock or not; false when `m` is none of it.
  bool on_unlocked(Client& c, const pb::ClientMessage& m) {
    const std::uint64_t seq = m.sequence();
    switch (m.command_case()) {
      case pb::ClientMessage::kHeartbeat:
        c.ack(seq, true, pb::OK, "");
        return true;
      case pb::ClientMessage::kSetStreamRate: {
        const double r = m.set_stream_rate().rate();
        const std::string error = stream_rate_error(r);
        if (!error.empty()) {
          c.ack(seq, false, pb::INVALID_ARGUMENT, error);
          return true;
        }
        c.rate = r;
        c.ack(seq, true, pb::OK, "");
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
    if (c.id != commander) {
      c.ack(seq, false, pb::LOCKED,
            commander == 0
                ? std::string("commands need the command lock: send Hello with command = true")
                : "the command lock is held by '" + commander_name() + "'");
      return;
    }
    if (m.command_case() == pb::ClientMessage::kTrajectory) {
      Trajectory* slot = loop.prepare_trajectory();
      if (slot == nullptr) {
        c.ack(seq, false, pb::NOT_ALLOWED, "busy: the previous trajectory has not been taken yet");
        return;
      }
      const std::string error =
          decode_trajectory(config, limits, dt, m.trajectory(), commanded, *slot);
      if (!error.empty()) {
        c.ack(seq, false, pb::INVALID_ARGUMENT, error);
        return;
      }
      Command t;
      t.kind = Command::Kind::kTrajectory;
      forward(c, seq, t, true);
      return;
    }
    const DecodedCommand d = decode_command(config, m);
    if (!d.ok()) {
      c.ack(seq, false, pb::INVALID_ARGUMENT, d.error);
      return;
    }
    forward(c, seq, d.command, false);
  }

  void forward(const Client& c, std::uint64_t seq, Command command, bool with_trajectory) {
    command.sequence = seq;
    command.session = c.id;
    if (!loop.send(command, with_trajectory, c.session->last_read()))
      c.ack(seq, false, pb::NOT_ALLOWED, "busy: the command queue is full");
  }

  void stream(Client& c, const LoopState& st) {
    pb::ServerMessage js;
    fill_joint_state(config, st.state, *js.mutable_joint_state());
    c.send(js);
    pb::ServerMessage cs;
    fill_controller_status(config, st, commander_name(), *cs.mutable_controller_status());
    c.send(cs);
  }

  void on_tick() {
    const LoopState& st = loop.latest();
    for (std::size_t j = 0; j < kMaxJoints; ++j) commanded[j] = st.state.commanded[j];
    CommandResult r;
    while (loop.pop_result(r)) {
      const auto it = clients.find(r.session);
      if (it == clients.end()) continue;
      it->second.ack(r.sequence, r.code == CommandResult::Code::kOk,
                     static_cast<pb::ErrorCode>(result_code(r.code)), result_message(config, r));
    }
    TrajectoryEvent e;
    while (loop.pop_event(e)) {
      pb::ServerMessage m;
      fill_trajectory_status(config, e, *m.mutable_trajectory_status());
      for (auto& [id, c] : clients) {
        if (c.hello) c.send(m);
      }
    }
    const auto now = Clock::now();
    for (auto& [id, c] : clients) {
      if (!c.hello || now < c.next_stream) continue;
      stream(c, st);
      const auto step =
          std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / c.rate));
      c.next_stream = std::max(c.next_stream + step, now);
    }
    tick.expires_after(kTick);
    tick.async_wait([this](std::error_code ec) {
      if (!ec) on_tick();
    });
  }
};

CommandServer::CommandServer(const ArmConfig& config, ControlLoop& loop, const std::string& host,
                             std::uint16_t port)
    : impl_(std::make_unique<Impl>(config, loop, host, port)) {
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

}  // namespace armlab::controller
