// armlab-controller against a flood and a stalled commander, as real processes (armlab-hil on
// a pty, the controller on loopback TCP): issue 32's findings 1 to 3.
//   1, 2  While 50 clients without the token reconnect junk (half of them bytes that are no
//         message, half a Hello they never authenticate) and seven observers and a commander
//         hold every place past Hello, an authenticated client connects and stops the arm
//         within 200 ms, 20 times of 20; the controller's memory stays under 64 MB.
//         ARMLAB_FLOOD_SECONDS (default 5) spreads the tries over a longer flood (30: the
//         issue's figure).
//   3     A commander that sends heartbeats but never reads loses the command lock within
//         the stated time and the arm stops; one that stops sending loses it after
//         --commander-silence; the emergency stop latches until reset.
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <functional>
#include <span>
#include <thread>

#include "armlab/common/framing.hpp"
#include "functional/flood_support.hpp"
#include "support/controller_fixture.hpp"
#include "support/env.hpp"
#include "support/sanitizers.hpp"

namespace armlab::test {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
namespace pb = armlab::controller::v1;

constexpr const char* kToken = "5d1e7a9c3b2f4e6a8c0d1f3b5a7c9e2d";

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// A raw TCP connection to the controller: writes framed messages or bytes, never reads unless
// asked (`receive_buffer` > 0 shrinks its receive buffer before connecting).
class Raw {
 public:
  explicit Raw(std::uint16_t port, int receive_buffer = 0)
      : fd_(::socket(AF_INET, SOCK_STREAM, 0)) {
    timeval tv{1, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    if (receive_buffer > 0)
      ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer, sizeof receive_buffer);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
  }
  ~Raw() { ::close(fd_); }
  Raw(const Raw&) = delete;
  Raw& operator=(const Raw&) = delete;

  [[nodiscard]] bool connected() const { return connected_; }
  bool write(std::string_view bytes) {
    std::size_t done = 0;
    while (connected_ && done < bytes.size()) {
      const ssize_t n = ::send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
      if (n <= 0) return false;
      done += static_cast<std::size_t>(n);
    }
    return connected_;
  }
  bool send(const pb::ClientMessage& m) {
    std::string framed;
    append_frame(framed, m.SerializeAsString());
    return write(framed);
  }
  // Reads until a JointState comes (within 2 s): its stamp, or 0.
  std::int64_t read_state_stamp() {
    FrameDecoder decoder(1U << 20);
    char buf[4096];
    const auto end = Clock::now() + 2s;
    while (Clock::now() < end) {
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) continue;
      decoder.feed(std::span<const char>(buf, static_cast<std::size_t>(n)));
      std::string_view payload;
      while (decoder.next(payload) == FrameDecoder::Status::kFrame) {
        pb::ServerMessage m;
        if (m.ParseFromArray(payload.data(), static_cast<int>(payload.size())) &&
            m.has_joint_state())
          return m.joint_state().stamp_ns();
      }
    }
    return 0;
  }
  // Reads and drops what comes until the controller closes (true) or `timeout` passes.
  bool drain_until_closed(std::chrono::milliseconds timeout, const std::atomic<bool>& go_on) {
    char buf[4096];
    const auto end = Clock::now() + timeout;
    while (Clock::now() < end && go_on) {
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n == 0) return true;
      if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return true;
    }
    return false;
  }

 private:
  int fd_;
  bool connected_ = false;
};

pb::ClientMessage hello(const std::string& name, bool command) {
  pb::ClientMessage m;
  m.set_sequence(1);
  m.mutable_hello()->set_client_name(name);
  m.mutable_hello()->set_protocol_version(1);
  m.mutable_hello()->set_command(command);
  return m;
}

// `n` threads that connect, send junk (even ones: bytes that are no message; odd ones: a Hello
// they never authenticate), wait to be closed, and connect again, until stopped.
class JunkFlood {
 public:
  JunkFlood(std::uint16_t port, std::size_t n) {
    for (std::size_t k = 0; k < n; ++k) {
      threads_.emplace_back([this, port, k] {
        while (on_) {
          Raw r(port);
          if (!r.connected()) continue;
          ++connections_;
          if (k % 2 == 0)
            (void)r.write("GET / HTTP/1.1\r\nHost: junk\r\n\r\n");
          else
            (void)r.send(hello("junk", k % 4 == 1));
          (void)r.drain_until_closed(3000ms, on_);
        }
      });
    }
  }
  ~JunkFlood() { stop(); }
  JunkFlood(const JunkFlood&) = delete;
  JunkFlood& operator=(const JunkFlood&) = delete;
  void stop() {
    on_ = false;
    for (auto& t : threads_)
      if (t.joinable()) t.join();
  }
  [[nodiscard]] std::uint64_t connections() const { return connections_.load(); }

 private:
  std::atomic<bool> on_{true};
  std::atomic<std::uint64_t> connections_{0};
  std::vector<std::thread> threads_;
};

class LockoutTest : public ControllerTest {
 protected:
  void start_with_token(std::vector<std::string> more = {}) {
    token_file_ = dir_.path() + "/controller.token";
    std::ofstream(token_file_) << kToken << "\n";
    more.insert(more.begin(), {"--token-file", token_file_});
    start({}, more);
  }
  std::unique_ptr<host::ControllerClient> client(const std::string& name, bool command,
                                                 const std::string& token = kToken) {
    return std::make_unique<host::ControllerClient>("127.0.0.1", port_, name, command, 3000ms,
                                                    token);
  }
  // A trajectory moving the waist to `to` over `seconds`.
  static host::JointTrajectory waist_to(double to, double seconds) {
    host::JointTrajectory t;
    t.joint_names = {"waist"};
    t.points.push_back({seconds, {to}, {}, {}});
    return t;
  }
  void flood_and_stop(std::size_t junk_clients);
  TempDir dir_;
  std::string token_file_;
};

// Finding 1 and 2 with `junk` flooding clients: see the file's comment.
void LockoutTest::flood_and_stop(std::size_t junk_clients) {
  start_with_token();
  const double flood_s = env_or("ARMLAB_FLOOD_SECONDS", 5U);
  constexpr int kTries = 20;
  // Given a commander moving the arm and seven idle observers: every regular place taken
  auto commander = client("commander", true);
  commander->set_torque(true);
  std::vector<std::unique_ptr<host::ControllerClient>> observers;
  for (int k = 0; k < 7; ++k) observers.push_back(client("observer " + std::to_string(k), false));
  const pid_t pid = controller_->pid();
  std::atomic<long> peak_kb{status_kb(pid, "VmRSS")};
  std::atomic<bool> sampling{true};
  std::thread sampler([&] {
    while (sampling) {
      peak_kb = std::max(peak_kb.load(), status_kb(pid, "VmRSS"));
      std::this_thread::sleep_for(10ms);
    }
  });
  // And 50 clients without the token reconnecting junk
  JunkFlood flood(port_, junk_clients);
  const auto flood_start = Clock::now();
  std::this_thread::sleep_for(500ms);
  // When an authenticated client connects and stops the arm, 20 times over the flood
  std::vector<double> took_ms;
  int stopped = 0;
  for (int i = 0; i < kTries; ++i) {
    const auto due =
        flood_start + std::chrono::duration_cast<Clock::duration>(
                          std::chrono::duration<double>(0.5 + (flood_s - 1.0) * i / (kTries - 1)));
    std::this_thread::sleep_until(due - 150ms);
    std::uint64_t id = 0;
    try {
      commander->reset_emergency_stop();
      id = commander->send_trajectory(waist_to(i % 2 ? -0.3 : 0.3, 3.0));
    } catch (const std::exception& e) {
      ADD_FAILURE() << "try " << i << ": the commander could not move the arm: " << e.what();
      continue;
    }
    std::this_thread::sleep_until(due);
    const auto t0 = Clock::now();
    try {
      auto stopper =
          host::connect_and_stop("127.0.0.1", port_, "stopper " + std::to_string(i), kToken);
      took_ms.push_back(ms_since(t0));
      const auto r = commander->wait_result(id, 2s);
      if (r && r->state == "ABORTED" && took_ms.back() <= 200.0) ++stopped;
    } catch (const std::exception& e) {
      took_ms.push_back(ms_since(t0));
      ADD_FAILURE() << "try " << i << " failed after " << took_ms.back() << " ms: " << e.what();
    }
  }
  const std::uint64_t junk = flood.connections();
  flood.stop();
  sampling = false;
  sampler.join();
  const long hwm_kb = status_kb(pid, "VmHWM");
  std::sort(took_ms.begin(), took_ms.end());
  std::printf(
      "flood of %zu clients %.1f s, %llu junk connections; %d of %d stopped within 200 ms; connect "
      "+ e-stop "
      "median %.1f ms, max %.1f ms; controller VmRSS peak %ld kB, VmHWM %ld kB\n",
      junk_clients, ms_since(flood_start) / 1000.0, static_cast<unsigned long long>(junk), stopped,
      kTries, took_ms.empty() ? -1.0 : took_ms[took_ms.size() / 2],
      took_ms.empty() ? -1.0 : took_ms.back(), peak_kb.load(), hwm_kb);
  // Then every try stopped the arm within 200 ms, and memory stayed under 64 MB
  EXPECT_EQ(stopped, kTries);
  EXPECT_GT(junk, 200U) << "the flood reconnected";
  if (kMemoryJudged) {
    EXPECT_LT(peak_kb.load(), 64 * 1024);
    EXPECT_LT(hwm_kb, 64 * 1024);
  }
  // And the observers were served throughout
  EXPECT_TRUE(observers.front()->connected());
  EXPECT_TRUE(commander->next_status(1s).estop_latched());
}

TEST_F(LockoutTest, UnderAFloodOfFiftyJunkClientsAnAuthenticatedClientStopsTheArmIn200ms) {
  flood_and_stop(50);
}

// More flooding clients than waiting places: they evict one another as fast as they connect.
TEST_F(LockoutTest, UnderAFloodOfOneHundredFiftyJunkClientsAnAuthenticatedClientStopsTheArm) {
  flood_and_stop(150);
}

TEST_F(LockoutTest, WithEveryPlaceTakenAFreshClientOnLoopbackStillStopsTheArm) {
  start();
  // Given six idle observers, one commander moving the arm and a waiting pool of silent
  // connections: the finding's five of five closed at once
  auto commander = connect("commander", true);
  commander->set_torque(true);
  std::vector<std::unique_ptr<host::ControllerClient>> observers;
  for (int k = 0; k < 7; ++k) observers.push_back(connect("idle " + std::to_string(k), false));
  std::vector<std::unique_ptr<Raw>> silent;
  for (int k = 0; k < 20; ++k) silent.push_back(std::make_unique<Raw>(port_));
  for (int i = 0; i < 5; ++i) {
    commander->reset_emergency_stop();
    const std::uint64_t id = commander->send_trajectory(waist_to(i % 2 ? -0.3 : 0.3, 3.0));
    std::this_thread::sleep_for(100ms);
    // When a fresh client connects and stops the arm
    const auto t0 = Clock::now();
    auto fresh = connect("fresh " + std::to_string(i), false);
    fresh->emergency_stop();
    const double took = ms_since(t0);
    // Then it got a place and the trajectory was stopped
    const auto r = commander->wait_result(id, 2s);
    ASSERT_TRUE(r) << "try " << i;
    EXPECT_EQ(r->state, "ABORTED") << r->reason;
    EXPECT_LT(took, 200.0) << "try " << i;
    const pb::ControllerStatus st = fresh->next_status(1s);
    EXPECT_TRUE(st.estop_latched());
    EXPECT_NE(st.estop_reason().find("'fresh " + std::to_string(i) + "'"), std::string::npos)
        << st.estop_reason();
  }
  // And a session in a reserved place may not command
  auto reserved = connect("reserved", false);
  try {
    reserved->hold();
    ADD_FAILURE() << "a reserved session's Hold was taken";
  } catch (const host::CommandRejected& e) {
    EXPECT_NE(std::string(e.what()).find("reserved places"), std::string::npos) << e.what();
  }
}

// The commander's lock seen from an observer: the time until no client holds it, or -1.
double ms_until_unlocked(host::ControllerClient& observer, Clock::time_point t0,
                         std::chrono::milliseconds within) {
  while (Clock::now() - t0 < within) {
    if (observer.next_status(500ms).command_client().empty()) return ms_since(t0);
  }
  return -1;
}

pb::ClientMessage numbered(std::uint64_t seq) {
  pb::ClientMessage m;
  m.set_sequence(seq);
  return m;
}

// Finding 3: a commander at `rate` Hz that sends heartbeats but never reads (its receive
// buffer `receive_buffer` bytes, 0: the system's) loses the lock; the time it took.
// With `echo`, its heartbeats say the one state it read (as a client whose reader hung while
// its heartbeat thread goes on); without, they say nothing (a client that never says).
double stalled_commander_loses_the_lock(std::uint16_t port, host::ControllerClient& observer,
                                        double rate, int receive_buffer, bool echo,
                                        std::chrono::milliseconds within) {
  Raw commander(port, receive_buffer);
  EXPECT_TRUE(commander.send(hello("stalled", true)));
  pb::ClientMessage m = numbered(2);
  m.mutable_set_stream_rate()->set_rate(rate);
  EXPECT_TRUE(commander.send(m));
  m = numbered(3);
  m.mutable_set_torque()->set_enable(true);
  EXPECT_TRUE(commander.send(m));
  std::this_thread::sleep_for(300ms);
  m = numbered(4);
  pb::JointTrajectory* t = m.mutable_trajectory();
  t->set_id(7);
  t->add_joint_names("waist");
  pb::Waypoint* w = t->add_points();
  w->set_time_from_start(30.0);
  w->add_positions(1.0);
  EXPECT_TRUE(commander.send(m));
  const std::int64_t stamp = echo ? commander.read_state_stamp() : 0;
  // It reads no more from here; with `echo`, it has read nothing newer than that state, taken
  // on the controller's monotonic clock, which is this process's steady clock too.
  const auto t0 = echo ? Clock::time_point(std::chrono::nanoseconds(stamp)) : Clock::now();
  std::atomic<bool> beating{true};
  std::thread beats([&] {
    for (std::uint64_t seq = 5; beating; ++seq) {
      pb::ClientMessage b = numbered(seq);
      b.mutable_heartbeat()->set_state_stamp_ns(stamp);
      (void)commander.send(b);
      std::this_thread::sleep_for(100ms);
    }
  });
  const double took = ms_until_unlocked(observer, t0, within);
  beating = false;
  beats.join();
  return took;
}

TEST_F(LockoutTest, ACommanderThatStopsReadingLosesTheLockWithinTheStatedTime) {
  start({}, {"--commander-stall", "1"});
  auto observer = connect("observer", false);
  // Given a commander at the default 50 Hz moving the arm, whose reader stops after one state
  // while its heartbeats go on (the finding: still holding the lock after 400 s); its time
  // counts from that state's stamp
  const double took = stalled_commander_loses_the_lock(port_, *observer, 50, 0, true, 10s);
  std::printf(
      "a commander that stopped reading at 50 Hz lost the lock after %.0f ms "
      "(--commander-stall 1)\n",
      took);
  // Then it lost the lock within the stated second (and a stream period and a heartbeat)
  ASSERT_GE(took, 0) << "still locked after 10 s:\n" << controller_->output();
  EXPECT_GE(took, 1000.0);
  EXPECT_LT(took, 1500.0);
  (void)controller_->wait_for_line("\x01 read what was logged", 300ms);
  EXPECT_NE(controller_->output().find("loses the command lock: the states it has read lag"),
            std::string::npos)
      << controller_->output();
  // And the arm stopped and holds
  std::this_thread::sleep_for(500ms);
  EXPECT_FALSE(observer->next_status(1s).moving());
  EXPECT_LT(std::abs(truth_velocity()[0]), 0.01);
  // And another client can take the lock at once (the station could start)
  auto station = connect("station", true);
  EXPECT_EQ(observer->next_status(1s).command_client(), "station");
}

TEST_F(LockoutTest, ACommanderThatNeverSaysWhatItReadLosesTheLockOnceItsSocketBacksUp) {
  start({}, {"--commander-stall", "1"});
  auto observer = connect("observer", false);
  // Given a commander at 1000 Hz into a 4 KiB receive buffer, reading nothing, saying nothing
  const double took = stalled_commander_loses_the_lock(port_, *observer, 1000, 4096, false, 15s);
  std::printf(
      "a commander not reading at 1000 Hz (4 KiB buffer, no stamps) lost the lock after "
      "%.0f ms\n",
      took);
  // Then it lost the lock once the socket's buffers had filled (the finding: 13.9 s)
  ASSERT_GE(took, 0) << "still locked after 15 s";
  std::this_thread::sleep_for(500ms);
  EXPECT_FALSE(observer->next_status(1s).moving());
}

TEST_F(LockoutTest, ACommanderWhoseHeartbeatsStopLosesTheLockAfterTheSilence) {
  start({}, {"--commander-silence", "1"});
  auto observer = connect("observer", false);
  auto quiet = connect("quiet", true);
  quiet->set_torque(true);
  // When its heartbeats stop
  quiet->stop_heartbeat();
  const auto t0 = Clock::now();
  const double took = ms_until_unlocked(*observer, t0, 5s);
  std::printf("a silent commander lost the lock after %.0f ms (--commander-silence 1)\n", took);
  // Then it lost the lock after the stated second, not much later
  EXPECT_GE(took, 850.0);
  EXPECT_LT(took, 1600.0);
  EXPECT_THROW(quiet->hold(), host::CommandRejected);
}

TEST_F(LockoutTest, TheEmergencyStopLatchesUntilResetAndTheCliStopsWhoeverHoldsTheLock) {
  start();
  auto commander = connect("commander", true);
  commander->set_torque(true);
  const std::uint64_t id = commander->send_trajectory(waist_to(0.6, 3.0));
  std::this_thread::sleep_for(300ms);
  const std::vector<std::string> cli{"--config",
                                     std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml",
                                     "--controller", "127.0.0.1:" + std::to_string(port_)};
  const auto run = [&](const std::string& what, std::string& out) {
    std::vector<std::string> args = cli;
    args.push_back(what);
    ChildProcess p(ARMLAB_HOST_EXE, args, true);
    const auto rc = p.wait_exit(15s);
    out = p.output();
    return rc ? *rc : -1;
  };
  // When armlab-host estop runs while another client holds the lock
  std::string out;
  EXPECT_EQ(run("estop", out), 0) << out;
  EXPECT_NE(out.find("estop: accepted"), std::string::npos) << out;
  EXPECT_NE(out.find("emergency stop LATCHED"), std::string::npos) << out;
  // Then the trajectory was stopped and the arm holds
  const auto r = commander->wait_result(id, 2s);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->state, "ABORTED");
  std::this_thread::sleep_for(300ms);
  const double held = truth()[0];
  // And motion, the gripper and torque on are refused, naming the latch
  const auto refused = [&](const std::function<void()>& f) {
    try {
      f();
    } catch (const host::CommandRejected& e) {
      EXPECT_EQ(e.code(), pb::NOT_ALLOWED);
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(refused([&] {
              (void)commander->send_trajectory(waist_to(-0.2, 1.0));
            }).find("the emergency stop is latched"),
            std::string::npos);
  EXPECT_NE(refused([&] { commander->gripper_open(); }).find("latched"), std::string::npos);
  EXPECT_NE(refused([&] { commander->set_torque(true); }).find("latched"), std::string::npos);
  const pb::ControllerStatus st = commander->next_status(1s);
  EXPECT_TRUE(st.estop_latched());
  EXPECT_NE(st.estop_reason().find("'armlab-host estop'"), std::string::npos) << st.estop_reason();
  EXPECT_GT(st.estop_stamp_ns(), 0);
  std::this_thread::sleep_for(300ms);
  EXPECT_NEAR(truth()[0], held, 0.005) << "the arm moved while latched";
  // And reset-estop is refused while another client holds the lock
  EXPECT_EQ(run("reset-estop", out), 2) << out;
  EXPECT_NE(out.find("needs the command lock, held by 'commander'"), std::string::npos) << out;
  // When the commander resets it, the arm moves again
  commander->reset_emergency_stop();
  EXPECT_FALSE(commander->next_status(1s).estop_latched());
  const std::uint64_t again = commander->send_trajectory(waist_to(held - 0.3, 1.0));
  const auto done = commander->wait_result(again, 4s);
  ASSERT_TRUE(done);
  EXPECT_EQ(done->state, "SUCCEEDED") << done->reason;
  EXPECT_NEAR(truth()[0], held - 0.3, 0.05);
}

TEST_F(LockoutTest, EdgeValuesAreRefusedWithReadableNumbers) {
  start();
  auto commander = connect("edges", true);
  commander->set_torque(true);
  const auto refusal = [&](const host::JointTrajectory& t) {
    try {
      (void)commander->send_trajectory(t);
    } catch (const host::CommandRejected& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  host::JointTrajectory tiny = waist_to(0.1, 1.0);
  tiny.points.push_back({1.0 + 2.3e-16, {0.2}, {}, {}});
  EXPECT_NE(refusal(tiny).find("waypoints must be at least 0.0001 s apart"), std::string::npos)
      << refusal(tiny);
  EXPECT_EQ(refusal(waist_to(1e300, 1.0)),
            "waypoint 0: waist 1.000e+300 rad exceeds upper limit 3.1416 rad");
  EXPECT_EQ(refusal(waist_to(0.1, 3600.000001)),
            "waypoint 0: time_from_start 3600.000001 s is beyond the longest trajectory, 3600 s");
  host::JointTrajectory loose = waist_to(0.1, 1.0);
  loose.path_tolerance = 1e308;
  EXPECT_EQ(refusal(loose),
            "path_tolerance 1e+308 rad exceeds the largest allowed, 0.5 rad (0 takes the "
            "controller's default)");
}

}  // namespace
}  // namespace armlab::test
