// The command server's sessions: their places (SessionPool), Hello and authentication, and
// the watch on the commander (command_server.hpp says the rules).
#include <spdlog/spdlog.h>

#include "armlab/common/auth.hpp"
#include "command_server_impl.hpp"

namespace armlab::controller {

namespace pb = armlab::controller::v1;
using Clock = std::chrono::steady_clock;

void CommandServer::Impl::on_open(const std::shared_ptr<io::FramedSession>& s) {
  const auto id = static_cast<std::uint32_t>(s->id());
  Client& c = clients[id];
  c.session = s;
  c.id = id;
  const std::uint32_t evicted = pool.open(id, Clock::now());
  if (evicted == 0) return;
  ++evictions;
  log.warn(
      "command server: {} sessions are waiting for their Hello, the limit: session {} gives "
      "way to a new connection ({} so far)",
      server_limits.max_waiting, evicted, evictions.load());
  close_session(evicted);
}

void CommandServer::Impl::close_session(std::uint32_t id) {
  pool.close(id);
  const auto it = clients.find(id);
  if (it != clients.end()) it->second.session->close();  // on_close comes later
}

void CommandServer::Impl::on_close(std::uint32_t id) {
  if (lock.release(id)) loop.client_seen(now(), false);  // the loop stops any motion at once
  pool.close(id);
  clients.erase(id);
}

std::string CommandServer::Impl::reserved_text() const {
  return "all " + std::to_string(server_limits.max_clients) +
         " places are taken: this session has one of the " +
         std::to_string(server_limits.reserved) +
         " reserved places, where it may only stop the arm (EmergencyStop, "
         "ResetEmergencyStop), for " +
         std::to_string(server_limits.reserved_lifetime.count()) + " ms";
}

bool CommandServer::Impl::take_place(Client& c, std::uint64_t seq) {
  std::uint32_t evicted = 0;
  const SessionPool::Place place = pool.admit(c.id, Clock::now(), evicted);
  if (evicted != 0) {
    log.warn("command server: reserved session {} gives way to session {}", evicted, c.id);
    close_session(evicted);
  }
  if (place != SessionPool::Place::kRegular && place != SessionPool::Place::kReserved) {
    ack(c, seq, false, pb::NOT_ALLOWED,
        "all " + std::to_string(server_limits.max_clients) + " places are taken");
    return false;
  }
  c.reserved = place == SessionPool::Place::kReserved;
  return true;
}

void CommandServer::Impl::on_hello(Client& c, std::uint64_t seq, const pb::Hello& h) {
  const std::string version = version_error(h.protocol_version());
  if (!version.empty()) {
    pool.mark(c.id);
    ack(c, seq, false, pb::VERSION_MISMATCH, version);
    return;
  }
  // Its first Hello makes a waiting session younger (once: a Hello again does not).
  if (!c.hello && !c.stepped) {
    c.stepped = true;
    pool.touch(c.id, Clock::now());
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

void CommandServer::Impl::on_authenticate(Client& c, std::uint64_t seq, const pb::Authenticate& a) {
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
    pool.mark(c.id);
    log.warn("command server: session {} failed to authenticate", c.id);
    ack(c, seq, false, pb::UNAUTHENTICATED,
        "authentication failed: the proof does not answer this session's challenge (a wrong "
        "token, or an answer replayed from another session)");
    return;
  }
  c.authenticated = true;
  accept_hello(c, seq, c.challenged_hello);
}

void CommandServer::Impl::accept_hello(Client& c, std::uint64_t seq, const pb::Hello& h) {
  if (h.lockstep() && sim == nullptr) {
    ack(c, seq, false, pb::INVALID_ARGUMENT,
        "Hello asks for lockstep, but this controller runs on the monotonic clock (start it "
        "with --lockstep PATH, the clock armlab-hil --lockstep made)");
    return;
  }
  if (!c.hello && !take_place(c, seq)) return;
  const auto now = this->now();
  c.hello = true;
  c.session->ready();  // the Hello deadline no longer applies
  c.name = h.client_name().empty() ? "session " + std::to_string(c.id) : h.client_name();
  if (c.reserved) {
    // An observer that may stop the arm; never the commander.
    const bool observer = !h.command();
    ack(c, seq, observer, observer ? pb::OK : pb::NOT_ALLOWED,
        (observer ? "observing; " : "") + reserved_text());
    return;
  }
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

void CommandServer::Impl::watch_sessions() {
  const auto wall = Clock::now();
  while (const std::uint32_t id = pool.expired(wall)) close_session(id);
  const auto it = clients.find(lock.holder());
  if (sim != nullptr || it == clients.end()) return;
  Client& c = it->second;
  if (c.session->queued_bytes() == 0) {
    c.backed_up = {};
  } else if (c.backed_up == Clock::time_point{}) {
    c.backed_up = wall;
  }
  // What it says it has read lags what was sent by more than the stall and a stream period,
  // or (whether it says or not) its output has not drained for the stall.
  const auto stall_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                            server_limits.commander_stall + stream_step(c))
                            .count();
  const bool behind = c.read_stamp_ns > 0 && c.sent_stamp_ns - c.read_stamp_ns > stall_ns;
  const bool stalled = behind || (c.backed_up != Clock::time_point{} &&
                                  wall - c.backed_up >= server_limits.commander_stall);
  const bool silent = wall - c.session->last_read() >= server_limits.commander_silence;
  if (!stalled && !silent) return;
  (void)lock.release(c.id);
  loop.client_seen(now(), false);  // the loop stops the arm and holds
  ++lock_losses;
  const std::string stall = std::to_string(server_limits.commander_stall.count()) + " ms";
  spdlog::warn("command server: '{}' (session {}) loses the command lock: {}", c.name, c.id,
               behind ? "the states it has read lag those sent by more than " + stall +
                            " (it has stopped reading)"
               : stalled ? "its output has not drained for " + stall + " (it has stopped reading)"
                         : "it has sent nothing for " +
                               std::to_string(server_limits.commander_silence.count()) + " ms");
}

}  // namespace armlab::controller
