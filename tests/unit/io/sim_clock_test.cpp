// The lockstep clock (io/sim_clock.hpp): when it moves, to where, whom it wakes, and what
// stops it: busy participants, messages in flight, bus bytes not yet read.
#include "armlab/io/sim_clock.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <thread>

#include "armlab/common/error.hpp"

namespace {

using armlab::io::SimClock;

class SimClockTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("armlab-sim-clock-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
    owner_ = SimClock::create(dir_ / "clock");
    other_ = SimClock::attach(dir_ / "clock");
  }
  void TearDown() override {
    other_.reset();
    owner_.reset();
    std::filesystem::remove_all(dir_);
  }
  // Advances with a stepper that records where the physics went.
  SimClock::Advance advance(std::uint64_t bus_read = 0) {
    return owner_->advance(bus_read, [this](std::int64_t t) { stepped_to_ = t; });
  }

  std::filesystem::path dir_;
  std::unique_ptr<SimClock> owner_, other_;
  std::int64_t stepped_to_ = -1;
};

TEST_F(SimClockTest, MovesToTheEarliestPostedTimeAndWakesOnlyThoseDue) {
  const int loop = other_->join("controller loop");
  const int host = other_->join("host", true);
  ASSERT_GE(loop, 0);
  ASSERT_GE(host, 0);
  EXPECT_FALSE(advance().moved) << "both are busy after join";
  (void)other_->post(loop, 5'000'000);
  EXPECT_FALSE(advance().moved) << "the host is still busy";
  (void)other_->post(host, 12'000'000);
  const SimClock::Advance a = advance();
  EXPECT_TRUE(a.moved);
  EXPECT_EQ(a.to, 5'000'000);
  EXPECT_EQ(stepped_to_, 5'000'000) << "the physics steps before the clock shows the time";
  EXPECT_EQ(other_->now_ns(), 5'000'000);
  EXPECT_TRUE(other_->busy(loop));
  EXPECT_FALSE(other_->busy(host));
  (void)other_->post(loop, 10'000'000);
  EXPECT_EQ(advance().to, 10'000'000);
  (void)other_->post(loop, 15'000'000);
  EXPECT_EQ(advance().to, 12'000'000) << "the host's deadline comes first";
  EXPECT_TRUE(other_->busy(host));
  EXPECT_FALSE(other_->busy(loop));
}

TEST_F(SimClockTest, MovesOnlyWhileADriverIsThere) {
  const int loop = other_->join("controller loop");
  (void)other_->post(loop, 5'000'000);
  EXPECT_FALSE(advance().moved);
  EXPECT_EQ(other_->now_ns(), 0);
  const int host = other_->join("host", true);
  (void)other_->post(host, SimClock::kNoDeadline);
  EXPECT_EQ(advance().to, 5'000'000);
  other_->leave(host);
  (void)other_->post(loop, 10'000'000);
  EXPECT_FALSE(advance().moved) << "the driver has left: the clock stops";
}

TEST_F(SimClockTest, MessagesInFlightAndUnreadBusBytesHoldIt) {
  const int host = other_->join("host", true);
  (void)other_->post(host, 1'000'000);
  other_->sent();
  EXPECT_FALSE(advance().moved) << "a message is in flight";
  other_->handled();
  other_->bus_written(20);
  EXPECT_FALSE(advance(12).moved) << "8 bus bytes not read yet";
  EXPECT_EQ(advance(20).to, 1'000'000);
}

TEST_F(SimClockTest, AKickMakesAWaiterBusyAndWakesIt) {
  const int host = other_->join("host", true);
  const std::uint32_t seq = other_->post(host, SimClock::kNoDeadline);
  EXPECT_FALSE(other_->busy(host));
  std::atomic<bool> woke{false};
  std::thread waiter([&] { woke = other_->wait(host, seq, std::chrono::seconds(5)); });
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  owner_->kick(host);
  waiter.join();
  EXPECT_TRUE(woke);
  EXPECT_TRUE(other_->busy(host));
  EXPECT_TRUE(advance().nobody_waits == false && !advance().moved) << "busy holds the clock";
}

TEST_F(SimClockTest, SleepUntilReturnsOnceTheEmulatorHasAdvancedThere) {
  const int host = other_->join("host", true);
  (void)other_->post(host, SimClock::kNoDeadline);
  const int loop = other_->join("controller loop");
  std::atomic<bool> stop{false};
  std::int64_t woke_at = -1;
  std::thread sleeper([&] {
    for (int k = 1; k <= 50; ++k) {
      if (!other_->sleep_until(loop, k * 5'000'000LL, &stop)) return;
    }
    woke_at = other_->now_ns();
  });
  // The emulator's side: advance whenever quiet, until the sleeper is done.
  for (int i = 0; i < 100000 && woke_at < 0; ++i) {
    (void)advance();
    owner_->wait_activity(owner_->activity(), std::chrono::microseconds(200));
  }
  stop = true;
  sleeper.join();
  EXPECT_EQ(woke_at, 250'000'000) << "50 periods of 5 ms";
}

TEST_F(SimClockTest, FreesTheSlotOfAProcessThatEnded) {
  const pid_t child = ::fork();
  if (child == 0) {
    // The child joins (busy) and ends without leaving.
    auto c = SimClock::attach(dir_ / "clock");
    (void)c->join("host", true);
    ::_exit(0);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  const int loop = other_->join("controller loop");
  (void)other_->post(loop, 3'000'000);
  const int host = other_->join("host", true);
  (void)other_->post(host, SimClock::kNoDeadline);
  EXPECT_FALSE(advance().moved) << "the dead host's slot says busy";
  const std::string fixed = owner_->recover(std::chrono::seconds(3));
  EXPECT_NE(fixed.find("freed the slot of 'host'"), std::string::npos) << fixed;
  EXPECT_EQ(advance().to, 3'000'000) << owner_->describe();
}

TEST_F(SimClockTest, AttachRefusesAFileThatIsNoClock) {
  const auto bad = dir_ / "not-a-clock";
  {
    std::FILE* f = std::fopen(bad.c_str(), "w");
    std::fputs("hello", f);
    std::fclose(f);
  }
  try {
    (void)SimClock::attach(bad);
    FAIL() << "attached to a 5-byte file";
  } catch (const armlab::IoError& e) {
    EXPECT_NE(std::string(e.what()).find("5 bytes"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)SimClock::attach(dir_ / "missing"), armlab::IoError);
}

}  // namespace
