// Unit tests of armlab::io: a FramedServer and FramedClient in one process over loopback
// (port 0): round trip, the size cap, a bad length, the idle deadline, the write queue's
// order and cap, and peers that close. The server's I/O thread and the client meet here, so
// these are thread tests too (ThreadSanitizer in CI, scripts/test-threads).
#include <gtest/gtest.h>

#include <asio.hpp>
#include <atomic>
#include <chrono>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "armlab/common/error.hpp"
#include "armlab/common/framing.hpp"
#include "armlab/io/framed_client.hpp"
#include "armlab/io/framed_server.hpp"
#include "camera.pb.h"

namespace armlab::io {
namespace {

using namespace std::chrono_literals;
using Read = FramedClient::Read;

template <typename Pred>
bool eventually(Pred pred, std::chrono::milliseconds within = 2000ms) {
  const auto end = std::chrono::steady_clock::now() + within;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

// An echo server; a payload "burst N" answers with N numbered payloads instead.
struct EchoServer {
  std::mutex mutex;
  std::vector<CloseReason> closed;  // guarded by mutex
  FramedServer server;

  explicit EchoServer(SessionLimits limits)
      : server("127.0.0.1", 0, limits,
               SessionHandlers{
                   .on_open = {},
                   .on_frame = [](FramedSession& s, std::string_view p) { answer(s, p); },
                   .on_close =
                       [this](FramedSession&, CloseReason r) {
                         const std::lock_guard lock(mutex);
                         closed.push_back(r);
                       },
                   .on_drained = {},
                   .on_oversized = {},
                   .on_refused = {},
               },
               "echo on") {
    server.start();
  }

  static void answer(FramedSession& s, std::string_view p) {
    if (p.starts_with("burst ")) {
      const int n = std::stoi(std::string(p.substr(6)));
      for (int i = 0; i < n; ++i) s.send("message " + std::to_string(i));
      return;
    }
    s.send(p);
  }

  std::vector<CloseReason> closes() {
    const std::lock_guard lock(mutex);
    return closed;
  }
};

std::string read_text(FramedClient& c, std::chrono::milliseconds timeout = 2000ms) {
  std::string_view p;
  const Read r = c.read_frame(p, timeout);
  if (r != Read::kMessage) return "<timeout>";
  return std::string(p);
}

// Writes raw bytes on a fresh connection and reads until the server closes it.
std::size_t raw_exchange(std::uint16_t port, const std::string& bytes) {
  asio::io_context io;
  asio::ip::tcp::socket s(io);
  s.connect({asio::ip::make_address("127.0.0.1"), port});
  asio::write(s, asio::buffer(bytes));
  std::array<char, 4096> buf{};
  std::size_t got = 0;
  std::error_code ec;
  while (!ec) got += s.read_some(asio::buffer(buf), ec);
  return got;
}

TEST(FramedIo, RoundTripOfPayloadsAndMessages) {
  EchoServer echo({});
  FramedClient client("echo", "127.0.0.1", echo.server.port(), 2000ms);
  // Given an empty, a short and a 300 kB payload (several reads on each side)
  std::string big(300000, '\0');
  for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<char>(i * 13);
  client.send("");
  client.send("ping");
  client.send(big);
  // Then each comes back whole, in order
  EXPECT_EQ(read_text(client), "");
  EXPECT_EQ(read_text(client), "ping");
  const std::string back = read_text(client);
  EXPECT_EQ(back.size(), big.size());
  EXPECT_TRUE(back == big);
  // And a protobuf message round-trips through send/read
  camera::v1::CameraSubscribe sub;
  sub.set_colour(true);
  sub.set_depth(false);
  client.send(sub);
  camera::v1::CameraSubscribe got;
  ASSERT_EQ(client.read(got, 2000ms), Read::kMessage);
  EXPECT_TRUE(got.colour());
  EXPECT_FALSE(got.depth());
  EXPECT_EQ(client.where(), "echo 127.0.0.1:" + std::to_string(echo.server.port()));
}

TEST(FramedIo, AFrameOverTheCapClosesTheSessionAndIsCounted) {
  SessionLimits limits;
  limits.max_message = 1000;
  EchoServer echo(limits);
  FramedClient client("echo", "127.0.0.1", echo.server.port(), 2000ms);
  // Given a payload at the cap, then one byte over it
  client.send(std::string(1000, 'a'));
  EXPECT_EQ(read_text(client).size(), 1000U);
  client.send(std::string(1001, 'b'));
  // Then the server closes the connection, counted as too large
  std::string_view p;
  EXPECT_THROW((void)client.read_frame(p, 2000ms), IoError);
  ASSERT_TRUE(eventually([&] { return echo.closes().size() == 1; }));
  EXPECT_EQ(echo.closes()[0], CloseReason::kTooLarge);
  EXPECT_EQ(echo.server.bad_frames(), 1U);
  EXPECT_EQ(echo.server.closes(CloseReason::kTooLarge), 1U);
  // And the server still serves others
  FramedClient other("echo", "127.0.0.1", echo.server.port(), 2000ms);
  other.send("still here");
  EXPECT_EQ(read_text(other), "still here");
}

TEST(FramedIo, ABadLengthClosesTheSessionWithoutAnAnswer) {
  EchoServer echo({});
  // Given eleven continuation bytes: no varint ends there
  const std::size_t answered = raw_exchange(echo.server.port(), std::string(11, '\xFF'));
  // Then nothing is answered and the session is closed as a bad length
  EXPECT_EQ(answered, 0U);
  ASSERT_TRUE(eventually([&] { return echo.server.bad_frames() == 1; }));
  EXPECT_EQ(echo.server.closes(CloseReason::kBadLength), 1U);
  // And a length announcing 1 GB is refused at its header, not waited for
  const std::string huge = "\x80\x80\x80\x80\x04";  // varint 1 << 30
  EXPECT_EQ(raw_exchange(echo.server.port(), huge), 0U);
  ASSERT_TRUE(eventually([&] { return echo.server.closes(CloseReason::kTooLarge) == 1; }));
}

TEST(FramedIo, AnIdlePeerIsClosedAfterTheDeadlineAndATalkingOneIsNot) {
  SessionLimits limits;
  limits.idle = 300ms;
  EchoServer echo(limits);
  FramedClient talking("echo", "127.0.0.1", echo.server.port(), 2000ms);
  FramedClient silent("echo", "127.0.0.1", echo.server.port(), 2000ms);
  const auto t0 = std::chrono::steady_clock::now();
  // Given one client that sends every 30 ms for 600 ms (a tenth of the deadline, so that a
  // loaded machine does not make it idle) and one that sends nothing
  for (int i = 0; i < 20; ++i) {
    talking.send("tick");
    EXPECT_EQ(read_text(talking), "tick");
    std::this_thread::sleep_for(30ms);
  }
  // Then only the silent one was closed, as idle, no sooner than the deadline
  std::string_view p;
  EXPECT_THROW((void)silent.read_frame(p, 10ms), IoError);
  const auto waited = std::chrono::steady_clock::now() - t0;
  EXPECT_GE(waited, 300ms);
  talking.send("still");
  EXPECT_EQ(read_text(talking), "still");
  ASSERT_TRUE(eventually([&] { return echo.server.closes(CloseReason::kIdle) == 1; }));
  EXPECT_EQ(echo.closes().size(), 1U);
}

TEST(FramedIo, ManyQueuedMessagesArriveInOrder) {
  SessionLimits limits;
  limits.max_queued = 64U << 20;
  EchoServer echo(limits);
  FramedClient client("echo", "127.0.0.1", echo.server.port(), 2000ms);
  // Given 20000 messages queued in one go
  client.send("burst 20000");
  // Then every one arrives, in order
  for (int i = 0; i < 20000; ++i) {
    const std::string m = read_text(client);
    ASSERT_EQ(m, "message " + std::to_string(i)) << "at " << i;
  }
  std::string_view p;
  EXPECT_EQ(client.read_frame(p, 20ms), Read::kTimeout);
}

TEST(FramedIo, AQueueOverItsCapClosesTheSession) {
  SessionLimits limits;
  limits.max_queued = 64U << 10;
  EchoServer echo(limits);
  FramedClient client("echo", "127.0.0.1", echo.server.port(), 2000ms);
  // Given 100000 messages (about 1.5 MB) queued faster than any write completes
  client.send("burst 100000");
  // Then the session is closed for its full queue, and the client sees the end
  ASSERT_TRUE(eventually([&] { return echo.server.closes(CloseReason::kQueueFull) == 1; }));
  std::string_view p;
  int received = 0;
  EXPECT_THROW(
      {
        while (client.read_frame(p, 2000ms) == Read::kMessage) ++received;
      },
      IoError);
  EXPECT_LT(received, 100000);
}

TEST(FramedIo, PeersThatCloseAreSeenOnBothSides) {
  EchoServer echo({});
  {
    // Given a client that connects, talks and goes away
    FramedClient client("echo", "127.0.0.1", echo.server.port(), 2000ms);
    client.send("bye");
    EXPECT_EQ(read_text(client), "bye");
  }
  // Then the server's session ends as closed by the peer
  ASSERT_TRUE(eventually([&] { return echo.server.closes(CloseReason::kPeerClosed) == 1; }));

  // Given a server that closes every session at its first frame
  FramedServer closing(
      "127.0.0.1", 0, {},
      SessionHandlers{.on_open = {},
                      .on_frame = [](FramedSession& s, std::string_view) { s.close(); },
                      .on_close = {},
                      .on_drained = {},
                      .on_oversized = {},
                      .on_refused = {}},
      "closing on");
  closing.start();
  FramedClient client("closing", "127.0.0.1", closing.port(), 2000ms);
  client.send("hello");
  // Then the client's read says the connection ended
  std::string_view p;
  try {
    (void)client.read_frame(p, 2000ms);
    ADD_FAILURE() << "read a frame from a closed session";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("receive: connection closed by the peer"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(closing.closes(CloseReason::kLocal), 1U);
}

TEST(FramedIo, ClientReadsTimeOutAndRefuseBadStreams) {
  // Given a raw server that answers nothing, then a bad length varint
  asio::io_context io;
  asio::ip::tcp::acceptor acceptor(io, {asio::ip::make_address("127.0.0.1"), 0});
  const std::uint16_t port = acceptor.local_endpoint().port();
  std::atomic<bool> go{false};
  std::thread peer([&] {
    asio::ip::tcp::socket s(io);
    acceptor.accept(s);
    while (!go) std::this_thread::sleep_for(1ms);
    asio::write(s, asio::buffer(std::string(11, '\xFF')));
    std::array<char, 16> buf{};
    std::error_code ec;
    (void)s.read_some(asio::buffer(buf), ec);  // until the client closes
  });
  FramedClient client("raw", "127.0.0.1", port, 2000ms);
  std::string_view p;
  // Then a read within 100 ms times out after about 100 ms
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(client.read_frame(p, 100ms), Read::kTimeout);
  const auto waited = std::chrono::steady_clock::now() - t0;
  EXPECT_GE(waited, 100ms);
  EXPECT_LT(waited, 1000ms);
  // And a bad length throws ProtocolError, then again on every later read
  go = true;
  EXPECT_THROW((void)client.read_frame(p, 2000ms), ProtocolError);
  EXPECT_THROW((void)client.read_frame(p, 2000ms), ProtocolError);
  client.shutdown();
  peer.join();
  // And nobody listening is an IoError naming the address
  acceptor.close();
  try {
    FramedClient none("raw", "127.0.0.1", port, 500ms);
    ADD_FAILURE() << "connected to a closed port";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("raw 127.0.0.1:" + std::to_string(port) + ": connect: "),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace armlab::io
