// armlab-controller with a token (--token-file), as a real process against armlab-hil: every
// session proves the token by HMAC-SHA256 over its own challenge; no token, a wrong one and an
// answer replayed from another session are refused with their reason; off loopback a token is
// required; armlab-host takes the token with --token-file.
#include <gtest/gtest.h>

#include <fstream>

#include "armlab/common/auth.hpp"
#include "armlab/io/framed_client.hpp"
#include "support/controller_fixture.hpp"

namespace armlab::test {
namespace {

using namespace std::chrono_literals;
using host::CommandRejected;
namespace pb = armlab::controller::v1;

constexpr const char* kToken = "9f2c4e1a7b3d5f608e1c2a4b6d8f0a1c";

class AuthTest : public ControllerTest {
 protected:
  void SetUp() override {
    token_file_ = dir_.path() + "/controller.token";
    std::ofstream(token_file_) << kToken << "\n";
    start({}, {"--token-file", token_file_});
  }
  std::unique_ptr<host::ControllerClient> connect_with(const std::string& token, bool command) {
    return std::make_unique<host::ControllerClient>("127.0.0.1", port_, "auth", command, 3000ms,
                                                    token);
  }
  TempDir dir_;
  std::string token_file_;
};

// The next message of type `which` on a raw session, within 5 s.
pb::ServerMessage next_of(io::FramedClient& c, pb::ServerMessage::MessageCase which) {
  pb::ServerMessage m;
  const auto end = std::chrono::steady_clock::now() + 5s;
  while (std::chrono::steady_clock::now() < end) {
    if (c.read(m, 500ms) == io::FramedClient::Read::kMessage && m.message_case() == which) return m;
  }
  ADD_FAILURE() << "no message of case " << which << " within 5 s";
  return {};
}

pb::ClientMessage hello(std::uint64_t seq) {
  pb::ClientMessage m;
  m.set_sequence(seq);
  m.mutable_hello()->set_client_name("raw");
  m.mutable_hello()->set_protocol_version(1);
  return m;
}

pb::ClientMessage authenticate(std::uint64_t seq, const std::string& proof) {
  pb::ClientMessage m;
  m.set_sequence(seq);
  m.mutable_authenticate()->set_proof(proof);
  return m;
}

TEST_F(AuthTest, TheRightTokenCommandsAndObserves) {
  auto commander = connect_with(kToken, true);
  EXPECT_NO_THROW(commander->set_torque(true));
  auto observer = connect_with(kToken, false);
  EXPECT_EQ(observer->state().joints_size(), 6);
  EXPECT_EQ(observer->status().command_client(), "auth");
}

TEST_F(AuthTest, NoTokenIsRefusedNamingTheOption) {
  for (const bool command : {true, false}) {
    try {
      connect_with("", command);
      ADD_FAILURE() << "a client without the token was accepted (command " << command << ")";
    } catch (const CommandRejected& e) {
      EXPECT_EQ(e.code(), pb::UNAUTHENTICATED) << e.what();
      EXPECT_NE(std::string(e.what()).find("--token-file"), std::string::npos) << e.what();
    }
  }
  // A session that ignores the challenge gets no state and its commands are refused.
  io::FramedClient c("controller", "127.0.0.1", port_, 3000ms);
  c.send(hello(1));
  EXPECT_EQ(next_of(c, pb::ServerMessage::kChallenge).challenge().sequence(), 1U);
  pb::ClientMessage torque;
  torque.set_sequence(2);
  torque.mutable_set_torque()->set_enable(true);
  c.send(torque);
  const pb::Ack a = next_of(c, pb::ServerMessage::kAck).ack();
  EXPECT_FALSE(a.accepted());
  EXPECT_EQ(a.code(), pb::UNAUTHENTICATED);
  EXPECT_EQ(a.message(), "authenticate first: answer the Challenge with Authenticate");
  EXPECT_EQ(hil_control_->state().servos(0).torque_enabled(), false);
}

TEST_F(AuthTest, AWrongTokenIsRefusedWithTheReason) {
  try {
    connect_with("not-the-token-0123456789abcdef", true);
    FAIL() << "a wrong token was accepted";
  } catch (const CommandRejected& e) {
    EXPECT_EQ(e.code(), pb::UNAUTHENTICATED);
    EXPECT_NE(std::string(e.what()).find("authentication failed"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("a wrong token"), std::string::npos) << e.what();
  }
  auto right = connect_with(kToken, true);  // the failure held no lock
  EXPECT_NO_THROW(right->set_torque(true));
}

TEST_F(AuthTest, AnAnswerReplayedOnAnotherSessionIsRefused) {
  // Given an answer that authenticated one session (seen on the wire)
  std::string nonce;
  std::string proof;
  {
    io::FramedClient a("controller", "127.0.0.1", port_, 3000ms);
    a.send(hello(1));
    nonce = next_of(a, pb::ServerMessage::kChallenge).challenge().nonce();
    ASSERT_EQ(nonce.size(), auth::kNonceBytes);
    proof = auth::prove(kToken, nonce);
    EXPECT_EQ(proof.find(kToken), std::string::npos);
    a.send(authenticate(2, proof));
    const pb::Ack ok = next_of(a, pb::ServerMessage::kAck).ack();
    ASSERT_TRUE(ok.accepted()) << ok.message();
    EXPECT_EQ(ok.sequence(), 2U);
    EXPECT_EQ(ok.message(), "observing");
  }
  // When another session replays it
  io::FramedClient b("controller", "127.0.0.1", port_, 3000ms);
  b.send(hello(1));
  const std::string fresh = next_of(b, pb::ServerMessage::kChallenge).challenge().nonce();
  EXPECT_NE(fresh, nonce) << "a challenge repeated";
  b.send(authenticate(2, proof));
  // Then it is refused, and the session stays unauthenticated
  const pb::Ack refused = next_of(b, pb::ServerMessage::kAck).ack();
  EXPECT_FALSE(refused.accepted());
  EXPECT_EQ(refused.code(), pb::UNAUTHENTICATED);
  EXPECT_NE(refused.message().find("replayed from another session"), std::string::npos)
      << refused.message();
  b.send(authenticate(3, auth::prove(kToken, fresh)));  // its challenge is spent
  const pb::Ack spent = next_of(b, pb::ServerMessage::kAck).ack();
  EXPECT_FALSE(spent.accepted());
  EXPECT_EQ(spent.message(), "no Challenge to answer: send Hello first");
}

TEST_F(AuthTest, ArmlabHostTakesTheTokenFile) {
  const std::string where = "127.0.0.1:" + std::to_string(port_);
  ChildProcess with(ARMLAB_HOST_EXE, {"--controller", where, "--token-file", token_file_, "state"},
                    true);
  EXPECT_EQ(with.wait_exit(10s).value_or(-99), 0) << with.output();
  EXPECT_NE(with.output().find("controller TORQUE_OFF"), std::string::npos) << with.output();
  ChildProcess without(ARMLAB_HOST_EXE, {"--controller", where, "state"}, true);
  EXPECT_EQ(without.wait_exit(10s).value_or(-99), 2) << without.output();
  EXPECT_NE(without.output().find("requires authentication"), std::string::npos)
      << without.output();
}

TEST(ControllerListen, OffLoopbackATokenFileIsRequired) {
  TempDir dir;
  ChildProcess p(controller_exe(), {"--port", dir.path() + "/nothing", "--listen", "0.0.0.0:0"},
                 true);
  EXPECT_EQ(p.wait_exit(5s).value_or(-99), 1) << p.output();
  EXPECT_NE(p.output().find("--listen 0.0.0.0:0 is not a loopback address"), std::string::npos)
      << p.output();
  EXPECT_NE(p.output().find("give --token-file"), std::string::npos) << p.output();
}

TEST(ControllerListen, AShortTokenIsRefusedNamingTheRule) {
  TempDir dir;
  std::ofstream(dir.path() + "/t") << "short\n";
  ChildProcess p(controller_exe(),
                 {"--port", dir.path() + "/nothing", "--token-file", dir.path() + "/t"}, true);
  EXPECT_EQ(p.wait_exit(5s).value_or(-99), 1) << p.output();
  EXPECT_NE(p.output().find("the token is 5 characters long, at least 16 are needed"),
            std::string::npos)
      << p.output();
}

}  // namespace
}  // namespace armlab::test
