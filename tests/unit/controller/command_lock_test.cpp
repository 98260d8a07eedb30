// CommandLock without a server: claims and releases by session id.
#include "armlab/controller/command_lock.hpp"

#include <gtest/gtest.h>

namespace armlab::controller {
namespace {

TEST(CommandLock, OneSessionAtATimeHoldsIt) {
  CommandLock lock;
  EXPECT_EQ(lock.holder(), 0U);
  EXPECT_TRUE(lock.claim(3));
  EXPECT_TRUE(lock.claim(3)) << "its own Hello again";
  EXPECT_FALSE(lock.claim(4)) << "held by 3";
  EXPECT_TRUE(lock.held_by(3));
  EXPECT_FALSE(lock.held_by(4));
  EXPECT_EQ(lock.holder(), 3U);
}

TEST(CommandLock, OnlyTheHolderReleasesIt) {
  CommandLock lock;
  EXPECT_FALSE(lock.release(3)) << "free: nothing to release";
  ASSERT_TRUE(lock.claim(3));
  EXPECT_FALSE(lock.release(4));
  EXPECT_TRUE(lock.held_by(3));
  EXPECT_TRUE(lock.release(3)) << "the holder left: its motion must stop";
  EXPECT_EQ(lock.holder(), 0U);
  EXPECT_TRUE(lock.claim(4)) << "free again";
}

TEST(CommandLock, NoSessionHoldsAFreeLock) {
  const CommandLock lock;
  EXPECT_FALSE(lock.held_by(0));
}

TEST(CommandLock, RefusalsSayWhatToDoOrWhoHoldsIt) {
  CommandLock lock;
  EXPECT_EQ(lock.refusal(""), "commands need the command lock: send Hello with command = true");
  ASSERT_TRUE(lock.claim(2));
  EXPECT_EQ(lock.refusal("station"), "the command lock is held by 'station'");
  EXPECT_EQ(CommandLock::held("station"),
            "the command lock is held by 'station'; connected as an observer");
}

}  // namespace
}  // namespace armlab::controller
