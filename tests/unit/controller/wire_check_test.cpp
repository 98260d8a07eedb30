// Unit tests of proto::lengths_fit (proto/wire_check.cpp), the look at a message's wire bytes
// before protobuf parses them: every message protobuf accepts passes, and a length-delimited
// field that runs past the bytes holding it is refused at any depth, so that a short frame
// cannot make the parser reserve the tens of megabytes it declares.
#include "armlab/proto/wire_check.hpp"

#include <google/protobuf/stubs/logging.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <string>

#include "controller.pb.h"

namespace armlab::proto {
namespace {

namespace pb = armlab::controller::v1;

std::string varint(std::uint64_t v) {
  std::string s;
  while (v >= 0x80) {
    s += static_cast<char>((v & 0x7F) | 0x80);
    v >>= 7;
  }
  s += static_cast<char>(v);
  return s;
}
std::string len_field(int number, const std::string& body) {
  return varint(static_cast<std::uint64_t>(number) << 3 | 2) + varint(body.size()) + body;
}
bool fits(const std::string& bytes) {
  return lengths_fit(*pb::ClientMessage::descriptor(), bytes);
}

pb::ClientMessage trajectory(int points) {
  pb::ClientMessage m;
  m.set_sequence(7);
  auto* t = m.mutable_trajectory();
  t->set_id(3);
  for (const char* j : {"waist", "shoulder", "elbow"}) t->add_joint_names(j);
  for (int i = 0; i < points; ++i) {
    auto* p = t->add_points();
    p->set_time_from_start(0.1 * (i + 1));
    for (int j = 0; j < 3; ++j) {
      p->add_positions(0.01 * i);
      p->add_velocities(0.0);
    }
  }
  return m;
}

TEST(WireCheck, MessagesOfEveryKindPass) {
  pb::ClientMessage hello;
  hello.set_sequence(1);
  hello.mutable_hello()->set_client_name("armlab-host");
  hello.mutable_hello()->set_protocol_version(1);
  pb::ClientMessage stop;
  stop.mutable_emergency_stop();
  pb::ClientMessage auth;
  auth.mutable_authenticate()->set_proof(std::string(32, '\xff'));
  for (const pb::ClientMessage& m : {hello, stop, auth, trajectory(1), trajectory(500)}) {
    const std::string bytes = m.SerializeAsString();
    EXPECT_TRUE(fits(bytes)) << m.ShortDebugString().substr(0, 200);
  }
  EXPECT_TRUE(fits("")) << "the empty message";
}

TEST(WireCheck, AFortyOneByteFrameDeclaringFortyFiveMegabytesIsRefused) {
  // scripts/hostile's junk frame that took the controller from 33 to 77 MB: a Hello whose
  // unknown field 469458059 declares a 45 MB string.
  const std::string hex =
      "cd13376e575f0d8936b9673552c1bae2752995615612e897974bd8c8ebfe6d3a7ab095c315e981e694";
  std::string frame;
  for (std::size_t i = 0; i < hex.size(); i += 2)
    frame += static_cast<char>(std::stoi(hex.substr(i, 2), nullptr, 16));
  ASSERT_EQ(frame.size(), 41U);
  EXPECT_FALSE(fits(frame));
}

TEST(WireCheck, AnOverlongFieldIsRefusedAtEveryDepth) {
  // At the top, in an unknown field: declares 45 MB, holds 3 bytes.
  EXPECT_FALSE(fits(varint(15 << 3 | 2) + varint(45'000'000) + "abc"));
  // Inside Hello (field 2), an unknown string longer than Hello's own bytes, though shorter
  // than the whole payload.
  const std::string inner = varint(9 << 3 | 2) + varint(40) + std::string(10, 'x');
  EXPECT_FALSE(fits(len_field(2, inner) + std::string(60, '\0')));
  // Inside a waypoint of a trajectory (ClientMessage 3 > JointTrajectory 3 > Waypoint 2
  // packed doubles): the packed field declares 800 bytes of 16.
  const std::string waypoint = varint(2 << 3 | 2) + varint(800) + std::string(16, '\0');
  EXPECT_FALSE(fits(len_field(3, len_field(3, waypoint))));
  // The same bytes with the right length pass.
  const std::string right = varint(2 << 3 | 2) + varint(16) + std::string(16, '\0');
  EXPECT_TRUE(fits(len_field(3, len_field(3, right))));
}

TEST(WireCheck, WhatProtobufRefusesAnywayMayBeRefused) {
  EXPECT_FALSE(fits(std::string("\x08\x80", 2))) << "a truncated varint";
  EXPECT_FALSE(fits(std::string("\x0c", 1))) << "an end-group with no group";
  EXPECT_FALSE(fits(std::string("\x00\x01", 2))) << "field number 0";
  // An unknown group walked to its end-group passes; one left open does not.
  EXPECT_TRUE(fits(varint(20 << 3 | 3) + varint(1 << 3) + varint(5) + varint(20 << 3 | 4)));
  EXPECT_FALSE(fits(varint(20 << 3 | 3) + varint(1 << 3) + varint(5)));
}

// Mutated messages: whatever protobuf parses passes the check (it never refuses a message
// the parser takes), and whatever it refuses protobuf also refuses.
TEST(WireCheck, NeverRefusesAMessageProtobufAccepts) {
  std::mt19937 rng(20261225);
  const std::string base = trajectory(20).SerializeAsString();
  int parsed = 0, refused = 0;
  const google::protobuf::LogSilencer quiet;  // the parser's complaints of bad UTF-8
  for (int i = 0; i < 20000; ++i) {
    // Half of them cut short; each with 1 or 2 bytes changed.
    std::string b =
        rng() % 2 == 0
            ? base
            : base.substr(0, std::uniform_int_distribution<std::size_t>(0, base.size())(rng));
    const int flips = std::uniform_int_distribution<int>(1, 2)(rng);
    for (int k = 0; k < flips && !b.empty(); ++k)
      b[std::uniform_int_distribution<std::size_t>(0, b.size() - 1)(rng)] =
          static_cast<char>(rng() & 0xFF);
    pb::ClientMessage m;
    const bool ok = m.ParseFromString(b);
    const bool fit = fits(b);
    parsed += ok ? 1 : 0;
    refused += fit ? 0 : 1;
    if (ok) {
      ASSERT_TRUE(fit) << "case " << i << ": protobuf parses " << b.size()
                       << " bytes that lengths_fit refuses";
    }
  }
  std::printf("20000 mutated trajectories: %d parsed, %d refused by lengths_fit\n", parsed,
              refused);
  EXPECT_GT(parsed, 1000) << "the mutations should leave many messages whole";
  EXPECT_GT(refused, 1000) << "and break many";
}

}  // namespace
}  // namespace armlab::proto
