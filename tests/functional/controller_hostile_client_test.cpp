// armlab-controller against hostile clients, as real processes (armlab-hil on a pty, the
// controller on loopback TCP): 150 connections announcing 4 MiB messages and sending all but
// one byte, held open, keep the controller's memory under 64 MB and a legitimate client
// served; a trajectory of 10^6 waypoints (53 MB) is refused by an Ack naming the limit and the
// session, with its command lock, goes on.
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <thread>

#include "armlab/common/framing.hpp"
#include "armlab/io/framed_client.hpp"
#include "functional/flood_support.hpp"
#include "support/controller_fixture.hpp"

namespace armlab::test {
namespace {

using namespace std::chrono_literals;
namespace pb = armlab::controller::v1;

// A raw TCP connection that writes what it is given (send timeout 3 s, no SIGPIPE) and is
// held open until destroyed.
class RawConnection {
 public:
  explicit RawConnection(std::uint16_t port) : fd_(::socket(AF_INET, SOCK_STREAM, 0)) {
    timeval tv{3, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
  }
  ~RawConnection() { ::close(fd_); }
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;

  // Bytes written before the peer closed or the send timed out.
  std::size_t write(std::string_view bytes) {
    std::size_t done = 0;
    while (connected_ && done < bytes.size()) {
      const ssize_t n = ::send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
      if (n <= 0) break;
      done += static_cast<std::size_t>(n);
    }
    return done;
  }

 private:
  int fd_;
  bool connected_ = false;
};

TEST_F(ControllerTest, OneHundredFiftyHeldOversizedMessagesKeepMemoryUnder64MB) {
  const pid_t pid = controller_->pid();
  const long before_kb = status_kb(pid, "VmRSS");
  // Given 150 connections, each announcing a 4 MiB message and sending all but its last byte
  constexpr std::size_t kAttackers = 150;
  constexpr std::size_t kAnnounced = 4U << 20;
  std::string attack;
  append_frame_header(attack, kAnnounced);
  attack.append(kAnnounced - 1, '\x01');
  std::vector<std::unique_ptr<RawConnection>> held(kAttackers);
  std::atomic<long> peak_kb{before_kb};
  std::atomic<bool> attacking{true};
  std::thread sampler([&] {
    while (attacking) {
      peak_kb = std::max(peak_kb.load(), status_kb(pid, "VmRSS"));
      std::this_thread::sleep_for(10ms);
    }
  });
  for (auto& h : held) h = std::make_unique<RawConnection>(port_);
  std::vector<std::thread> writers;
  std::atomic<std::size_t> written{0};
  for (std::size_t w = 0; w < 10; ++w) {
    writers.emplace_back([&, w] {
      for (std::size_t k = w; k < kAttackers; k += 10) written += held[k]->write(attack);
    });
  }
  for (auto& t : writers) t.join();
  // When they are held open past the Hello deadline
  std::this_thread::sleep_for(2500ms);
  attacking = false;
  sampler.join();
  const long after_kb = status_kb(pid, "VmRSS");
  const long hwm_kb = status_kb(pid, "VmHWM");
  std::printf(
      "controller VmRSS: %ld kB before, %ld kB peak sampled, %ld kB after; VmHWM %ld kB; "
      "%zu attack bytes written\n",
      before_kb, peak_kb.load(), after_kb, hwm_kb, written.load());
  // Then its memory stayed under 64 MB
  EXPECT_LT(peak_kb.load(), 64 * 1024) << "VmRSS peaked at " << peak_kb.load() << " kB";
  EXPECT_LT(hwm_kb, 64 * 1024) << "VmHWM " << hwm_kb << " kB";
  EXPECT_GT(written.load(), 8 * kAnnounced / 2) << "the attack's bytes were sent";
  // And the surplus connections gave way to newer ones (the waiting pool, 64 places) and
  // were logged, the silent ones dropped at the Hello deadline
  (void)controller_->wait_for_line("\x01 read what was logged", 300ms);
  EXPECT_NE(controller_->output().find("gives way to a new connection"), std::string::npos)
      << controller_->output();
  EXPECT_NE(controller_->output().find("no Hello within 1000 ms"), std::string::npos)
      << controller_->output();
  // And a legitimate client gets state while the attackers still hold their sockets (once
  // the controller has dropped those that took a place)
  std::unique_ptr<host::ControllerClient> client;
  const auto end = std::chrono::steady_clock::now() + 5s;
  while (!client && std::chrono::steady_clock::now() < end) {
    try {
      client = connect("legitimate", false);
    } catch (const std::exception&) {
      std::this_thread::sleep_for(100ms);
    }
  }
  ASSERT_TRUE(client) << "no legitimate client served within 5 s";
  const pb::JointState st = client->next_state(2000ms);
  EXPECT_EQ(static_cast<std::size_t>(st.joints_size()), config_.joints.size());
}

// A ClientMessage's bytes holding a trajectory of `waypoints` waypoints of the five arm
// joints (positions only, 53 bytes each), `sequence` first, built without the message object
// (10^6 waypoints as objects would take hundreds of MB).
std::string huge_trajectory_bytes(const ArmConfig& config, std::uint64_t sequence,
                                  std::size_t waypoints) {
  pb::JointTrajectory one;
  pb::Waypoint* w = one.add_points();
  w->set_time_from_start(1.0);
  for (std::size_t j = 0; j < config.arm_joint_count(); ++j) w->add_positions(0.0);
  const std::string point = one.SerializeAsString();  // the points field of one waypoint
  pb::JointTrajectory head;
  head.set_id(9);
  for (std::size_t j = 0; j < config.arm_joint_count(); ++j)
    head.add_joint_names(config.joints[j].name);
  std::string body = head.SerializeAsString();
  body.reserve(body.size() + waypoints * point.size());
  for (std::size_t k = 0; k < waypoints; ++k) body += point;
  pb::ClientMessage seq;
  seq.set_sequence(sequence);
  std::string bytes = seq.SerializeAsString();
  bytes.push_back(static_cast<char>((pb::ClientMessage::kTrajectoryFieldNumber << 3) | 2));
  append_frame(bytes, body);  // the length-delimited trajectory field
  return bytes;
}

// The next Ack on `c` (state messages skipped).
pb::Ack next_ack(io::FramedClient& c) {
  pb::ServerMessage m;
  const auto end = std::chrono::steady_clock::now() + 10s;
  while (std::chrono::steady_clock::now() < end) {
    if (c.read(m, 1000ms) == io::FramedClient::Read::kMessage && m.has_ack()) return m.ack();
  }
  ADD_FAILURE() << "no Ack within 10 s";
  return {};
}

TEST_F(ControllerTest, ATrajectoryOfAMillionWaypointsIsRefusedByAnAckAndTheSessionGoesOn) {
  // Given a commanding client
  io::FramedClient c("controller", "127.0.0.1", port_, 3000ms);
  pb::ClientMessage hello;
  hello.set_sequence(1);
  hello.mutable_hello()->set_client_name("huge");
  hello.mutable_hello()->set_protocol_version(1);
  hello.mutable_hello()->set_command(true);
  c.send(hello);
  ASSERT_TRUE(next_ack(c).accepted());
  // When it sends a trajectory of 10^6 waypoints
  const std::string huge = huge_trajectory_bytes(config_, 42, 1'000'000);
  ASSERT_GT(huge.size(), 50U << 20);
  c.send(huge);
  // Then an Ack refuses it, with its sequence, naming the size and the limit
  const pb::Ack refused = next_ack(c);
  EXPECT_EQ(refused.sequence(), 42U);
  EXPECT_FALSE(refused.accepted());
  EXPECT_EQ(refused.code(), pb::INVALID_ARGUMENT);
  EXPECT_EQ(refused.message(), "message of " + std::to_string(huge.size()) +
                                   " bytes exceeds the limit of 262144 bytes (a trajectory has "
                                   "at most 512 waypoints)");
  // And the session goes on, still holding the command lock
  pb::ClientMessage beat;
  beat.set_sequence(43);
  beat.mutable_heartbeat();
  c.send(beat);
  const pb::Ack alive = next_ack(c);
  EXPECT_EQ(alive.sequence(), 43U);
  EXPECT_TRUE(alive.accepted());
  try {
    auto other = connect("second", true);
    ADD_FAILURE() << "a second client took the command lock";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("huge"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace armlab::test
