#include "armlab/host/clients/controller_client.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <map>
#include <mutex>
#include <thread>

#include "armlab/common/auth.hpp"
#include "armlab/host/clients/host_clock.hpp"
#include "armlab/io/framed_client.hpp"
#include "armlab/io/sim_clock.hpp"
#include "controller.pb.h"

namespace armlab::host {

namespace pb = armlab::controller::v1;
using Clock = std::chrono::steady_clock;

namespace {

// How long the reader waits at a time before it looks whether it should stop.
constexpr std::chrono::milliseconds kReadSlice{500};

}  // namespace

struct ControllerClient::Impl {
  std::unique_ptr<io::FramedClient> client;
  std::chrono::milliseconds timeout{};
  std::thread reader;
  std::thread heartbeat;
  std::atomic<bool> stopping{false};
  std::atomic<bool> beating{false};
  std::atomic<bool> alive{true};

  // Lockstep: the shared clock, and whether the messages are counted yet (from the Hello's
  // Ack on; proto/controller.proto, Hello.lockstep).
  io::SimClock* sim = clock::simulated();
  std::atomic<bool> counting{false};
  std::atomic<int> heartbeat_slot{-1};  // the heartbeat thread's, kicked to end its sleep
  std::uint64_t hello_sequence = 0;

  std::mutex mutex;  // guards everything below
  std::condition_variable changed;
  std::vector<int> waiters;               // lockstep: the slots of the threads waiting on `changed`
  std::vector<std::uint64_t> heartbeats;  // lockstep: heartbeats whose Acks nobody waits for
  std::uint64_t sequence = 0;
  std::uint64_t next_trajectory = 1;
  std::map<std::uint64_t, pb::Ack> acks;
  std::map<std::uint64_t, std::string> challenges;  // nonces, by the Hello's sequence
  std::map<std::uint64_t, pb::TrajectoryStatus> finals;
  pb::JointState state;
  std::uint64_t state_count = 0;
  pb::ControllerStatus status;
  std::uint64_t status_count = 0;

  void read_loop() {
    try {
      while (!stopping) {
        pb::ServerMessage m;
        // A timeout looks at `stopping` again; a message that does not parse is skipped.
        const io::FramedClient::Read r = client->read(m, kReadSlice);
        if (r == io::FramedClient::Read::kMessage) take(m);
        if (r == io::FramedClient::Read::kUnparsed) {
          const std::lock_guard lock(mutex);
          clock::kick(waiters);
        }
        // Lockstep: handled once whoever waits for it is awake (take() kicked it).
        if (r != io::FramedClient::Read::kTimeout && counting) sim->handled();
      }
    } catch (const Error&) {
      // the connection ended or its stream broke: the client is no longer connected
    }
    const std::lock_guard lock(mutex);
    alive = false;
    changed.notify_all();
    clock::kick(waiters);
  }

  void take(const pb::ServerMessage& m) {
    const std::lock_guard lock(mutex);
    switch (m.message_case()) {
      case pb::ServerMessage::kAck: {
        const std::uint64_t seq = m.ack().sequence();
        if (sim != nullptr && seq == hello_sequence && m.ack().accepted()) counting = true;
        const auto beat = std::find(heartbeats.begin(), heartbeats.end(), seq);
        if (beat != heartbeats.end()) {
          heartbeats.erase(beat);
          break;
        }
        acks[seq] = m.ack();
        break;
      }
      case pb::ServerMessage::kChallenge:
        challenges[m.challenge().sequence()] = m.challenge().nonce();
        break;
      case pb::ServerMessage::kJointState:
        state = m.joint_state();
        ++state_count;
        break;
      case pb::ServerMessage::kControllerStatus:
        status = m.controller_status();
        ++status_count;
        break;
      case pb::ServerMessage::kTrajectoryStatus: {
        const auto st = m.trajectory_status().state();
        if (st == pb::TrajectoryStatus::SUCCEEDED || st == pb::TrajectoryStatus::ABORTED ||
            st == pb::TrajectoryStatus::PREEMPTED) {
          finals[m.trajectory_status().id()] = m.trajectory_status();
        }
        break;
      }
      default:
        break;
    }
    changed.notify_all();
    clock::kick(waiters);
  }

  // Waits on `changed` under `lock` on the host's clock (host_clock.hpp).
  template <typename Ready>
  bool wait(std::unique_lock<std::mutex>& lock, std::chrono::milliseconds within, Ready ready) {
    return clock::wait_for(lock, changed, waiters, within, ready);
  }

  // Sends a message and waits for its Ack (the client's timeout unless given); throws
  // CommandRejected on refusal.
  pb::Ack call(pb::ClientMessage& m, std::chrono::milliseconds wait = {}) {
    return wait_ack(send_numbered(m), wait);
  }

  // `heartbeat`: its Ack is dropped on arrival (lockstep does not wait for it).
  std::uint64_t send_numbered(pb::ClientMessage& m, bool is_heartbeat = false) {
    std::uint64_t seq = 0;
    {
      const std::lock_guard lock(mutex);
      seq = ++sequence;
      if (is_heartbeat) heartbeats.push_back(seq);
      if (m.command_case() == pb::ClientMessage::kHello) hello_sequence = seq;
    }
    m.set_sequence(seq);
    // Before it can arrive; a lockstep Hello is counted too (the controller counts it handled).
    if (counting || (sim != nullptr && m.command_case() == pb::ClientMessage::kHello)) sim->sent();
    client->send(m);
    return seq;
  }

  // Says Hello; answers the controller's Challenge, if it sends one, with `token`.
  void hello(pb::ClientMessage& m, const std::string& token) {
    const std::uint64_t seq = send_numbered(m);
    std::string nonce;
    {
      std::unique_lock lock(mutex);
      if (!wait(lock, timeout,
                [&] { return acks.count(seq) > 0 || challenges.count(seq) > 0 || !alive; })) {
        throw IoError("armlab-controller: no answer to Hello within " +
                      std::to_string(timeout.count()) + " ms");
      }
      if (challenges.count(seq) == 0) {
        lock.unlock();
        wait_ack(seq, timeout);  // here already, or the connection closed
        return;
      }
      nonce = challenges[seq];
      challenges.erase(seq);
    }
    if (token.empty()) {
      throw CommandRejected(pb::UNAUTHENTICATED,
                            "armlab-controller requires authentication: give the token it was "
                            "started with (--token-file)");
    }
    pb::ClientMessage a;
    a.mutable_authenticate()->set_proof(auth::prove(token, nonce));
    call(a);
  }

  pb::Ack wait_ack(std::uint64_t seq, std::chrono::milliseconds wait) {
    if (wait.count() == 0) wait = timeout;
    std::unique_lock lock(mutex);
    if (!this->wait(lock, wait, [&] { return acks.count(seq) > 0 || !alive; })) {
      throw IoError("armlab-controller: no acknowledgement within " + std::to_string(wait.count()) +
                    " ms");
    }
    if (acks.count(seq) == 0) throw IoError("armlab-controller: connection closed");
    const pb::Ack a = acks[seq];
    acks.erase(seq);
    if (!a.accepted()) throw CommandRejected(a.code(), a.message());
    return a;
  }

  void shutdown() {
    stopping = true;
    {
      const std::lock_guard lock(mutex);
      changed.notify_all();  // wakes the heartbeat thread
    }
    client->shutdown();  // wakes the reader
    if (const int slot = heartbeat_slot.load(); sim != nullptr && slot >= 0) sim->kick(slot);
    if (reader.joinable()) reader.join();
    if (heartbeat.joinable()) heartbeat.join();
  }

  void send_heartbeats() {
    while (!stopping) {
      try {
        // Lockstep: 100 ms of simulated time, the thread's own slot waiting meanwhile.
        if (sim != nullptr) {
          heartbeat_slot = clock::my_slot();
          if (!clock::sleep_for(std::chrono::milliseconds(100), &stopping)) continue;
        } else {
          // Woken at once by shutdown() (the reader's last notify): a client given up on, as
          // when a connection closes before its Hello, is gone without waiting out a beat.
          std::unique_lock lock(mutex);
          changed.wait_for(lock, std::chrono::milliseconds(100), [&] { return stopping.load(); });
        }
        if (!beating || stopping || !alive) continue;
        pb::ClientMessage m;
        {
          // The newest state read: the controller sees that this client reads its stream.
          const std::lock_guard lock(mutex);
          m.mutable_heartbeat()->set_state_stamp_ns(state_count > 0 ? state.stamp_ns() : 0);
        }
        if (sim != nullptr) {
          // Not waited for: this thread keeps the clock only as long as it sends.
          (void)send_numbered(m, true);
        } else {
          call(m);
        }
      } catch (const Error&) {
      }
    }
  }
};

ControllerClient::ControllerClient(const std::string& host, std::uint16_t port,
                                   const std::string& name, bool command,
                                   std::chrono::milliseconds timeout, const std::string& token)
    : impl_(std::make_unique<Impl>()) {
  impl_->timeout = timeout;
  impl_->client = std::make_unique<io::FramedClient>("armlab-controller", host, port, timeout);
  impl_->reader = std::thread([this] { impl_->read_loop(); });
  impl_->heartbeat = std::thread([this] { impl_->send_heartbeats(); });
  pb::ClientMessage m;
  m.mutable_hello()->set_client_name(name);
  m.mutable_hello()->set_protocol_version(1);
  m.mutable_hello()->set_command(command);
  m.mutable_hello()->set_lockstep(impl_->sim != nullptr);
  try {
    impl_->hello(m, token);
  } catch (...) {
    impl_->shutdown();  // the destructor does not run for a constructor that throws
    throw;
  }
  impl_->beating = command;
}

ControllerClient::~ControllerClient() {
  impl_->shutdown();
}

std::uint64_t ControllerClient::send_trajectory(const JointTrajectory& t) {
  pb::ClientMessage m;
  pb::JointTrajectory* o = m.mutable_trajectory();
  std::uint64_t id = t.id;
  if (id == 0) {
    const std::lock_guard lock(impl_->mutex);
    id = impl_->next_trajectory++;
  }
  o->set_id(id);
  for (const std::string& n : t.joint_names) o->add_joint_names(n);
  for (const TrajectoryPoint& p : t.points) {
    pb::Waypoint* w = o->add_points();
    w->set_time_from_start(p.time_from_start);
    for (const double v : p.positions) w->add_positions(v);
    for (const double v : p.velocities) w->add_velocities(v);
    for (const double v : p.accelerations) w->add_accelerations(v);
  }
  o->set_interpolation(
      t.interpolation == JointTrajectory::Interpolation::kLinear  ? pb::INTERPOLATION_LINEAR
      : t.interpolation == JointTrajectory::Interpolation::kCubic ? pb::INTERPOLATION_CUBIC
                                                                  : pb::INTERPOLATION_DEFAULT);
  o->set_path_tolerance(t.path_tolerance);
  o->set_goal_tolerance(t.goal_tolerance);
  o->set_goal_time_tolerance(t.goal_time_tolerance);
  {
    const std::lock_guard lock(impl_->mutex);
    impl_->finals.erase(id);  // an id used again must not find the old result
  }
  impl_->call(m);
  return id;
}

std::optional<TrajectoryResult> ControllerClient::wait_result(std::uint64_t id,
                                                              std::chrono::milliseconds timeout) {
  std::unique_lock lock(impl_->mutex);
  if (!impl_->wait(lock, timeout, [&] { return impl_->finals.count(id) > 0 || !impl_->alive; }) ||
      impl_->finals.count(id) == 0) {
    return std::nullopt;
  }
  const pb::TrajectoryStatus& s = impl_->finals[id];
  TrajectoryResult r;
  r.id = id;
  r.succeeded = s.state() == pb::TrajectoryStatus::SUCCEEDED;
  r.state = pb::TrajectoryStatus::State_Name(s.state());
  r.reason = s.reason();
  r.max_tracking_error = s.max_tracking_error();
  r.final_error = s.final_error();
  return r;
}

TrajectoryResult ControllerClient::execute(const JointTrajectory& t,
                                           std::chrono::milliseconds timeout) {
  const std::uint64_t id = send_trajectory(t);
  const auto r = wait_result(id, timeout);
  if (!r)
    throw IoError("trajectory " + std::to_string(id) + ": no result within " +
                  std::to_string(timeout.count()) + " ms");
  return *r;
}

namespace {
template <typename F>
void simple(ControllerClient::Impl& impl, F&& fill) {
  pb::ClientMessage m;
  fill(m);
  impl.call(m);
}
}  // namespace

void ControllerClient::hold() {
  simple(*impl_, [](pb::ClientMessage& m) { m.mutable_hold(); });
}
void ControllerClient::stop() {
  simple(*impl_, [](pb::ClientMessage& m) { m.mutable_stop(); });
}
void ControllerClient::emergency_stop() {
  simple(*impl_, [](pb::ClientMessage& m) { m.mutable_emergency_stop(); });
}
void ControllerClient::reset_emergency_stop() {
  simple(*impl_, [](pb::ClientMessage& m) { m.mutable_reset_emergency_stop(); });
}
void ControllerClient::set_torque(bool enable) {
  simple(*impl_, [&](pb::ClientMessage& m) { m.mutable_set_torque()->set_enable(enable); });
}
void ControllerClient::gripper_open(double effort) {
  simple(*impl_, [&](pb::ClientMessage& m) {
    m.mutable_gripper()->set_action(pb::GripperCommand::OPEN);
    m.mutable_gripper()->set_effort(effort);
  });
}
void ControllerClient::gripper_close(double effort) {
  simple(*impl_, [&](pb::ClientMessage& m) {
    m.mutable_gripper()->set_action(pb::GripperCommand::CLOSE);
    m.mutable_gripper()->set_effort(effort);
  });
}
void ControllerClient::gripper_position(double position, double effort) {
  simple(*impl_, [&](pb::ClientMessage& m) {
    m.mutable_gripper()->set_action(pb::GripperCommand::POSITION);
    m.mutable_gripper()->set_position(position);
    m.mutable_gripper()->set_effort(effort);
  });
}
void ControllerClient::reboot_servo(std::uint8_t id, std::chrono::milliseconds timeout) {
  pb::ClientMessage m;
  m.mutable_reboot_servo()->set_id(id);
  impl_->call(m, timeout);
}
void ControllerClient::clear_fault() {
  simple(*impl_, [](pb::ClientMessage& m) { m.mutable_clear_fault(); });
}
void ControllerClient::set_stream_rate(double hz) {
  simple(*impl_, [&](pb::ClientMessage& m) { m.mutable_set_stream_rate()->set_rate(hz); });
}
void ControllerClient::stop_heartbeat() {
  impl_->beating = false;
}

pb::JointState ControllerClient::state() {
  std::unique_lock lock(impl_->mutex);
  if (!impl_->wait(lock, impl_->timeout, [&] { return impl_->state_count > 0 || !impl_->alive; }) ||
      impl_->state_count == 0) {
    throw IoError("armlab-controller: no state received");
  }
  return impl_->state;
}

pb::JointState ControllerClient::next_state(std::chrono::milliseconds timeout) {
  std::unique_lock lock(impl_->mutex);
  const std::uint64_t seen = impl_->state_count;
  if (!impl_->wait(lock, timeout, [&] { return impl_->state_count > seen || !impl_->alive; }) ||
      impl_->state_count == seen) {
    throw IoError("armlab-controller: no new state within " + std::to_string(timeout.count()) +
                  " ms");
  }
  return impl_->state;
}

pb::ControllerStatus ControllerClient::status() {
  std::unique_lock lock(impl_->mutex);
  if (!impl_->wait(lock, impl_->timeout,
                   [&] { return impl_->status_count > 0 || !impl_->alive; }) ||
      impl_->status_count == 0) {
    throw IoError("armlab-controller: no status received");
  }
  return impl_->status;
}

pb::ControllerStatus ControllerClient::next_status(std::chrono::milliseconds timeout) {
  std::unique_lock lock(impl_->mutex);
  const std::uint64_t seen = impl_->status_count;
  if (!impl_->wait(lock, timeout, [&] { return impl_->status_count > seen || !impl_->alive; }) ||
      impl_->status_count == seen) {
    throw IoError("armlab-controller: no new status within " + std::to_string(timeout.count()) +
                  " ms");
  }
  return impl_->status;
}

bool ControllerClient::connected() const {
  return impl_->alive;
}

std::vector<double> present_joints(ControllerClient& c, std::size_t n, bool commanded) {
  const pb::JointState s = c.next_state(std::chrono::milliseconds(1000));
  std::vector<double> q;
  for (int i = 0; i < s.joints_size() && q.size() < n; ++i) {
    q.push_back(commanded ? s.joints(i).commanded_position() : s.joints(i).position());
  }
  return q;
}

void torque_on_if_off(ControllerClient& c) {
  if (c.status().lifecycle() == pb::ControllerStatus::TORQUE_OFF) {
    spdlog::info("torque was off: turning it on");
    c.set_torque(true);
  }
}

std::unique_ptr<ControllerClient> connect_and_stop(const std::string& host, std::uint16_t port,
                                                   const std::string& name,
                                                   const std::string& token,
                                                   std::chrono::milliseconds budget) {
  const auto end = Clock::now() + budget;
  for (int attempt = 1;; ++attempt) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now());
    try {
      auto c = std::make_unique<ControllerClient>(
          host, port, name, false, std::max(left, std::chrono::milliseconds(50)), token);
      c->emergency_stop();
      return c;
    } catch (const CommandRejected&) {
      throw;
    } catch (const IoError& e) {
      if (Clock::now() >= end)
        throw IoError("emergency stop: no connection got through in " +
                      std::to_string(budget.count()) + " ms (" + std::to_string(attempt) +
                      " tries): " + e.what());
      spdlog::debug("emergency stop: try {} closed ({}), again", attempt, e.what());
    }
  }
}

}  // namespace armlab::host
