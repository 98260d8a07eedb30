// Unit tests of armlab::io's defences against hostile peers, over loopback (port 0): a frame
// over the cap read past and reported while the session goes on, the session cap, the
// handshake deadline, and write buffers reused across sends. Thread tests too (the server's
// I/O thread and its clients; ThreadSanitizer in CI, scripts/test-threads).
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

namespace armlab::io {
namespace {

using namespace std::chrono_literals;
using Read = FramedClient::Read;

template <typename Pred>
bool eventually(Pred pred, std::chrono::milliseconds within = 3000ms) {
  const auto end = std::chrono::steady_clock::now() + within;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

// Echoes payloads; "hello" completes the handshake; an oversized frame is answered
// "oversized <length> <first bytes>".
struct GuardedServer {
  std::mutex mutex;
  std::vector<std::uint64_t> refusals;  // guarded by mutex
  FramedServer server;

  explicit GuardedServer(SessionLimits limits)
      : server("127.0.0.1", 0, limits, handlers(), "guarded on") {
    server.start();
  }

  SessionHandlers handlers() {
    SessionHandlers h;
    h.on_frame = [](FramedSession& s, std::string_view p) {
      if (p == "hello") s.ready();
      s.send(p);
    };
    h.on_oversized = [](FramedSession& s, std::uint64_t length, std::string_view head) {
      s.send("oversized " + std::to_string(length) + " " + std::string(head));
    };
    h.on_refused = [this](std::uint64_t refused) {
      const std::lock_guard lock(mutex);
      refusals.push_back(refused);
    };
    return h;
  }
};

std::string read_text(FramedClient& c, std::chrono::milliseconds timeout = 3000ms) {
  std::string_view p;
  if (c.read_frame(p, timeout) != Read::kMessage) return "<timeout>";
  return std::string(p);
}

TEST(FramedIoLimits, AFrameOverTheCapIsReadPastAndTheSessionGoesOn) {
  SessionLimits limits;
  limits.max_message = 1000;
  GuardedServer guarded(limits);
  FramedClient client("guarded", "127.0.0.1", guarded.server.port(), 2000ms);
  // Given 3 MB over a 1000-byte cap, between two small frames
  std::string big(3'000'000, 'x');
  big.replace(0, 5, "HEAD:");
  client.send("one");
  client.send(big);
  client.send("two");
  // Then the small ones are echoed, the big one reported with its length and first bytes
  EXPECT_EQ(read_text(client), "one");
  const std::string report = read_text(client);
  EXPECT_EQ(report.substr(0, 23), "oversized 3000000 HEAD:") << report;
  EXPECT_EQ(report.size(), std::string("oversized 3000000 ").size() + FrameDecoder::kSkippedHead);
  EXPECT_EQ(read_text(client), "two");
  // And it is counted, the session left open
  EXPECT_EQ(guarded.server.oversized(), 1U);
  EXPECT_EQ(guarded.server.bad_frames(), 1U);
  EXPECT_EQ(guarded.server.closes(CloseReason::kTooLarge), 0U);
  EXPECT_EQ(guarded.server.open_sessions(), 1U);
}

TEST(FramedIoLimits, ConnectionsBeyondTheCapAreClosedAtOnceAndCounted) {
  SessionLimits limits;
  limits.max_sessions = 2;
  GuardedServer guarded(limits);
  // Given two sessions open
  FramedClient a("a", "127.0.0.1", guarded.server.port(), 2000ms);
  FramedClient b("b", "127.0.0.1", guarded.server.port(), 2000ms);
  a.send("hello");
  b.send("hello");
  EXPECT_EQ(read_text(a), "hello");
  EXPECT_EQ(read_text(b), "hello");
  EXPECT_EQ(guarded.server.open_sessions(), 2U);
  // When a third connects, it is closed without an answer and counted
  FramedClient c("c", "127.0.0.1", guarded.server.port(), 2000ms);
  std::string_view p;
  EXPECT_THROW((void)c.read_frame(p, 3000ms), IoError);
  ASSERT_TRUE(eventually([&] { return guarded.server.refused() == 1; }))
      << guarded.server.refused();
  {
    const std::lock_guard lock(guarded.mutex);
    EXPECT_EQ(guarded.refusals, std::vector<std::uint64_t>{1});
  }
  // Then once one of the two leaves, a new one is served
  a.shutdown();
  ASSERT_TRUE(eventually([&] { return guarded.server.open_sessions() == 1; }))
      << guarded.server.open_sessions();
  FramedClient d("d", "127.0.0.1", guarded.server.port(), 2000ms);
  d.send("hello");
  EXPECT_EQ(read_text(d), "hello");
}

TEST(FramedIoLimits, ASessionWithoutHandshakeIsClosedAtTheDeadline) {
  SessionLimits limits;
  limits.handshake = 300ms;
  GuardedServer guarded(limits);
  // Given one peer that completes the handshake and one that only talks
  FramedClient polite("polite", "127.0.0.1", guarded.server.port(), 2000ms);
  FramedClient chatty("chatty", "127.0.0.1", guarded.server.port(), 2000ms);
  polite.send("hello");
  EXPECT_EQ(read_text(polite), "hello");
  const auto t0 = std::chrono::steady_clock::now();
  chatty.send("not a handshake");
  // Then the chatty one is closed about 300 ms after its accept, talk or not
  EXPECT_EQ(read_text(chatty), "not a handshake");
  std::string_view p;
  EXPECT_THROW((void)chatty.read_frame(p, 3000ms), IoError);
  const auto waited = std::chrono::steady_clock::now() - t0;
  EXPECT_GE(waited, 250ms);
  EXPECT_LT(waited, 2000ms);
  ASSERT_TRUE(eventually([&] { return guarded.server.closes(CloseReason::kHandshake) == 1; }));
  // And the polite one is kept
  std::this_thread::sleep_for(400ms);
  polite.send("still here");
  EXPECT_EQ(read_text(polite), "still here");
  EXPECT_EQ(guarded.server.closes(CloseReason::kHandshake), 1U);
}

TEST(FramedIoLimits, SendsInterleavedWithSharedFramesKeepTheirOrder) {
  // Given a server that answers each frame with owned sends around a shared frame
  auto shared = std::make_shared<std::string>();
  append_frame(*shared, "shared");
  SessionHandlers h;
  h.on_frame = [&](FramedSession& s, std::string_view p) {
    for (int i = 0; i < 3; ++i) s.send(std::string(p) + " " + std::to_string(i));
    s.send_framed(shared);
    s.send(std::string(p) + " last");
  };
  FramedServer server("127.0.0.1", 0, {}, h, "order on");
  server.start();
  FramedClient client("order", "127.0.0.1", server.port(), 2000ms);
  // When it is asked 50 times
  for (int k = 0; k < 50; ++k) client.send("q" + std::to_string(k));
  // Then every answer comes whole and in order
  for (int k = 0; k < 50; ++k) {
    const std::string q = "q" + std::to_string(k);
    for (int i = 0; i < 3; ++i) ASSERT_EQ(read_text(client), q + " " + std::to_string(i));
    ASSERT_EQ(read_text(client), "shared");
    ASSERT_EQ(read_text(client), q + " last");
  }
}

}  // namespace
}  // namespace armlab::io
