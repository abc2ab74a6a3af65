// The display's single-producer / single-consumer ring: order, drops when full (counted, the
// producer never waits), no allocation on push, and order under a concurrent consumer.
#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <thread>

#include "sim_host/display/display_sample.hpp"
#include "sim_host/display/display_server.hpp"
#include "sim_host/display/spsc_ring.hpp"
#include "tests/support/alloc_counter.hpp"

namespace needle::display {
namespace {

TEST(SpscRing, KeepsOrder) {
  SpscRing<int, 8> ring;
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(ring.push(i));
  int v = -1;
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(ring.pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(ring.pop(v));
  // Wrap around the end of the storage several times.
  for (int i = 0; i < 100; ++i) {
    ASSERT_TRUE(ring.push(i));
    ASSERT_TRUE(ring.pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_EQ(ring.dropped(), 0u);
}

TEST(SpscRing, FullRingDropsNewestAndCounts) {
  SpscRing<int, 4> ring;
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(ring.push(i));
  EXPECT_FALSE(ring.push(4));
  EXPECT_FALSE(ring.push(5));
  EXPECT_EQ(ring.dropped(), 2u);
  EXPECT_EQ(ring.pushed(), 4u);
  EXPECT_EQ(ring.size(), 4u);
  int v = -1;
  for (int i = 0; i < 4; ++i) {  // what was kept is the oldest, in order
    ASSERT_TRUE(ring.pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_TRUE(ring.push(6));  // room again after the consumer caught up
  ASSERT_TRUE(ring.pop(v));
  EXPECT_EQ(v, 6);
}

TEST(SpscRing, PushOfADisplaySampleDoesNotAllocate) {
  auto ring = std::make_unique<DisplayServer::Ring>();  // allocated once, before the guard
  DisplaySample sample;
  {
    test::AllocationGuard guard;
    for (std::size_t i = 0; i < DisplayServer::Ring::kCapacity + 10;
         ++i) {  // also the full-ring path
      sample.cycle = i;
      ring->push(sample);
    }
    EXPECT_EQ(guard.count(), 0u);
  }
  EXPECT_EQ(ring->dropped(), 10u);
}

TEST(SpscRing, ConcurrentConsumerSeesIncreasingSequence) {
  SpscRing<std::uint64_t, 64> ring;
  constexpr std::uint64_t kCount = 200000;
  std::uint64_t received = 0, last = 0;
  bool ordered = true;
  std::thread consumer([&] {
    std::uint64_t v = 0;
    while (true) {
      if (ring.pop(v)) {
        if (v == kCount + 1) break;  // end marker
        ordered = ordered && v > last;
        last = v;
        ++received;
      }
    }
  });
  for (std::uint64_t i = 1; i <= kCount; ++i) ring.push(i);
  const std::uint64_t dropped = ring.dropped();  // exact: only this thread pushes
  while (!ring.push(kCount + 1)) std::this_thread::yield();
  consumer.join();
  EXPECT_TRUE(ordered);
  EXPECT_EQ(received + dropped, kCount);  // every element arrived or was counted as dropped
}

}  // namespace
}  // namespace needle::display
