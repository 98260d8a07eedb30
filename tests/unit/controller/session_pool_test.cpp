// SessionPool without sockets: where a session stands and who gives way, against a flood.
#include "armlab/controller/session_pool.hpp"

#include <gtest/gtest.h>

namespace armlab::controller {
namespace {

using Place = SessionPool::Place;
using namespace std::chrono_literals;
const SessionPool::Clock::time_point t0{std::chrono::hours(1)};

PoolLimits small() {
  PoolLimits l;
  l.max_waiting = 3;
  l.max_clients = 2;
  l.reserved = 1;
  l.reserved_lifetime = 10s;
  return l;
}

TEST(SessionPool, AFloodOfWaitingSessionsNeverTakesAPlacePastHello) {
  // Given two clients past Hello
  SessionPool pool(small());
  std::uint32_t evicted = 0;
  ASSERT_EQ(pool.open(1, t0), 0U);
  ASSERT_EQ(pool.open(2, t0), 0U);
  ASSERT_EQ(pool.admit(1, t0, evicted), Place::kRegular);
  ASSERT_EQ(pool.admit(2, t0, evicted), Place::kRegular);
  // When 100 connections come and never say Hello
  for (std::uint32_t id = 10; id < 110; ++id) (void)pool.open(id, t0 + 1ms * id);
  // Then only 3 of them wait, and the two clients keep their places
  EXPECT_EQ(pool.count(Place::kWaiting), 3U);
  EXPECT_EQ(pool.count(Place::kRegular), 2U);
  EXPECT_EQ(pool.place(1), Place::kRegular);
  EXPECT_EQ(pool.place(109), Place::kWaiting);
  EXPECT_EQ(pool.place(10), Place::kNone) << "the oldest gave way";
}

TEST(SessionPool, TheOldestWaitingSessionGivesWayAndAMarkedOneFirst) {
  SessionPool pool(small());
  (void)pool.open(1, t0);
  (void)pool.open(2, t0 + 1ms);
  (void)pool.open(3, t0 + 2ms);
  // Session 1 said Hello late (a step): younger than 2
  pool.touch(1, t0 + 3ms);
  EXPECT_EQ(pool.open(4, t0 + 4ms), 2U);
  // Session 3 broke the protocol: it goes before the older session 1
  pool.mark(3);
  EXPECT_EQ(pool.open(5, t0 + 5ms), 3U);
  EXPECT_EQ(pool.open(6, t0 + 6ms), 1U);
  EXPECT_EQ(pool.count(Place::kWaiting), 3U);
}

TEST(SessionPool, WhenEveryRegularPlaceIsTakenAHelloGetsAReservedOneAndTheNewestWins) {
  PoolLimits l = small();
  l.max_waiting = 8;
  SessionPool pool(l);
  std::uint32_t evicted = 0;
  for (std::uint32_t id = 1; id <= 4; ++id) (void)pool.open(id, t0);
  ASSERT_EQ(pool.admit(1, t0, evicted), Place::kRegular);
  ASSERT_EQ(pool.admit(2, t0, evicted), Place::kRegular);
  // When two more say Hello with one reserved place
  EXPECT_EQ(pool.admit(3, t0 + 1s, evicted), Place::kReserved);
  EXPECT_EQ(evicted, 0U);
  EXPECT_EQ(pool.admit(4, t0 + 2s, evicted), Place::kReserved);
  // Then the newest took the oldest's reserved place
  EXPECT_EQ(evicted, 3U);
  EXPECT_EQ(pool.count(Place::kReserved), 1U);
  // And a regular place freed is a regular place again
  pool.close(1);
  (void)pool.open(5, t0 + 3s);
  EXPECT_EQ(pool.admit(5, t0 + 3s, evicted), Place::kRegular);
  // And a session past Hello keeps its place on a Hello again
  EXPECT_EQ(pool.admit(4, t0 + 4s, evicted), Place::kReserved);
  EXPECT_EQ(evicted, 0U);
}

TEST(SessionPool, AReservedPlaceIsHeldForItsLifetimeOnly) {
  SessionPool pool(small());
  std::uint32_t evicted = 0;
  for (std::uint32_t id = 1; id <= 3; ++id) (void)pool.open(id, t0);
  (void)pool.admit(1, t0, evicted);
  (void)pool.admit(2, t0, evicted);
  ASSERT_EQ(pool.admit(3, t0, evicted), Place::kReserved);
  EXPECT_EQ(pool.expired(t0 + 9999ms), 0U);
  EXPECT_EQ(pool.expired(t0 + 10s), 3U);
  EXPECT_EQ(pool.expired(t0 + 1h), 3U) << "regular places never expire";
  pool.close(3);
  EXPECT_EQ(pool.expired(t0 + 1h), 0U);
}

TEST(SessionPool, WithoutReservedPlacesAHelloBeyondTheLimitWaitsOn) {
  PoolLimits l = small();
  l.reserved = 0;
  SessionPool pool(l);
  std::uint32_t evicted = 0;
  for (std::uint32_t id = 1; id <= 3; ++id) (void)pool.open(id, t0);
  (void)pool.admit(1, t0, evicted);
  (void)pool.admit(2, t0, evicted);
  EXPECT_EQ(pool.admit(3, t0, evicted), Place::kWaiting);
  EXPECT_EQ(pool.admit(99, t0, evicted), Place::kNone) << "unknown session";
}

}  // namespace
}  // namespace armlab::controller
