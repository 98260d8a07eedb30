// Unit tests of the lock-free handoffs between the socket thread and the control loop
// (controller/include/armlab/controller/realtime.hpp) with a real second thread: large items
// written in place through an SpscQueue arrive whole and in order, and LatestValue's reader
// only ever sees whole values, never older than one it has seen. Built with
// -fsanitize=thread (ARMLAB_SANITIZE=thread) these are also the data-race checks.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <thread>

#include "armlab/controller/realtime.hpp"

namespace armlab::controller {
namespace {

// An item too large to copy atomically: every word holds the same number.
struct Block {
  std::array<std::uint64_t, 64> words{};
  void fill(std::uint64_t n) { words.fill(n); }
  [[nodiscard]] bool whole() const {
    for (const std::uint64_t w : words) {
      if (w != words[0]) return false;
    }
    return true;
  }
};

TEST(RealtimeHandoff, SpscItemsWrittenInPlaceArriveWholeAndInOrder) {
  constexpr std::uint64_t kItems = 20'000;
  SpscQueue<Block, 8> queue;
  // Given a producer filling slots in place, as the socket thread fills trajectories
  std::thread producer([&] {
    for (std::uint64_t n = 1; n <= kItems;) {
      Block* slot = queue.prepare();
      if (slot == nullptr) {
        std::this_thread::yield();
        continue;
      }
      slot->fill(n++);
      queue.commit();
    }
  });
  // When a consumer reads them where they lie
  std::uint64_t expected = 1;
  std::uint64_t broken = 0;
  while (expected <= kItems) {
    Block* item = queue.front();
    if (item == nullptr) {
      std::this_thread::yield();
      continue;
    }
    if (!item->whole() || item->words[0] != expected) ++broken;
    expected = item->words[0] + 1;
    queue.pop();
  }
  producer.join();
  // Then every item came whole, each after the one before
  EXPECT_EQ(broken, 0U) << "of " << kItems << " items";
  EXPECT_EQ(queue.front(), nullptr);
}

TEST(RealtimeHandoff, LatestValueIsAlwaysWholeAndNeverGoesBack) {
  constexpr std::uint64_t kValues = 200'000;
  LatestValue<Block> latest;
  std::atomic<bool> done{false};
  // Given a writer publishing every value, as the loop publishes its state each cycle
  std::thread writer([&] {
    for (std::uint64_t n = 1; n <= kValues; ++n) {
      latest.back().fill(n);
      latest.publish();
    }
    done = true;
  });
  // When a reader takes the newest whenever it looks
  std::uint64_t seen = 0;
  std::uint64_t torn = 0;
  std::uint64_t backwards = 0;
  std::uint64_t updates = 0;
  while (seen < kValues) {
    const bool finished = done;  // before update(): every value was published by then
    if (!latest.update()) {
      if (finished) {
        ADD_FAILURE() << "the last value " << kValues << " never arrived; saw " << seen;
        break;
      }
      continue;
    }
    ++updates;
    const Block& v = latest.front();
    if (!v.whole()) ++torn;
    if (v.words[0] < seen) ++backwards;
    seen = v.words[0];
  }
  writer.join();
  // Then no value was torn or older than one seen before, and the last one arrived
  EXPECT_EQ(torn, 0U) << "of " << updates << " updates";
  EXPECT_EQ(backwards, 0U) << "of " << updates << " updates";
  EXPECT_EQ(seen, kValues);
}

}  // namespace
}  // namespace armlab::controller
