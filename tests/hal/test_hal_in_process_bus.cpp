// The in-process bus behaves like a CAN bus for the HAL: broadcast to every other port in
// order, no echo to the sender, bounded queues whose overflow is counted, a fault hook, and a
// bus-off state that refuses sends until restart().
#include <gtest/gtest.h>

#include "hal/port/in_process_bus.hpp"

namespace needle::hal {
namespace {

can::CanFrame frame(std::uint32_t id, std::uint8_t first_byte) {
  can::CanFrame f;
  f.id = id;
  f.length = 1;
  f.data[0] = first_byte;
  return f;
}

TEST(HalInProcessBus, BroadcastInOrderWithoutEcho) {
  InProcessBus bus;
  CanPort& a = bus.open_port();
  CanPort& b = bus.open_port();
  CanPort& c = bus.open_port();
  for (std::uint8_t i = 0; i < 10; ++i) ASSERT_EQ(a.send(frame(0x100 + i, i)), SendResult::kSent);
  ReceivedFrame rx;
  EXPECT_FALSE(a.receive(rx)) << "no local echo";
  for (CanPort* p : {&b, &c}) {
    for (std::uint8_t i = 0; i < 10; ++i) {
      ASSERT_TRUE(p->receive(rx));
      EXPECT_EQ(rx.frame.id, 0x100u + i);
      EXPECT_EQ(rx.frame.data[0], i);
    }
    EXPECT_FALSE(p->receive(rx));
  }
  EXPECT_EQ(a.counters().tx_frames, 10u);
  EXPECT_EQ(b.counters().rx_frames, 10u);
}

TEST(HalInProcessBus, FullQueueDropsAreCounted) {
  InProcessBus bus(8);
  CanPort& a = bus.open_port();
  CanPort& b = bus.open_port();
  for (int i = 0; i < 20; ++i) a.send(frame(0x100, 0));
  EXPECT_EQ(b.counters().rx_dropped, 12u);
  int received = 0;
  ReceivedFrame rx;
  while (b.receive(rx)) ++received;
  EXPECT_EQ(received, 8);
}

TEST(HalInProcessBus, HookDropsDuplicatesAndAlters) {
  InProcessBus bus;
  CanPort& a = bus.open_port();
  CanPort& b = bus.open_port();
  bus.set_hook([](can::CanFrame& f) {
    if (f.id == 0x101) return InProcessBus::HookAction::kDrop;
    if (f.id == 0x102) return InProcessBus::HookAction::kDuplicate;
    if (f.id == 0x103) f.data[0] ^= 0xFF;
    return InProcessBus::HookAction::kDeliver;
  });
  a.send(frame(0x101, 1));
  a.send(frame(0x102, 2));
  a.send(frame(0x103, 3));
  ReceivedFrame rx;
  ASSERT_TRUE(b.receive(rx));
  EXPECT_EQ(rx.frame.id, 0x102u);
  ASSERT_TRUE(b.receive(rx));
  EXPECT_EQ(rx.frame.id, 0x102u);
  ASSERT_TRUE(b.receive(rx));
  EXPECT_EQ(rx.frame.data[0], 3 ^ 0xFF);
  EXPECT_FALSE(b.receive(rx));
}

TEST(HalInProcessBus, BusOffRefusesUntilRestart) {
  InProcessBus bus;
  CanPort& a = bus.open_port();
  CanPort& b = bus.open_port();
  bus.force_bus_off();
  EXPECT_EQ(a.bus_state(), BusState::kBusOff);
  EXPECT_EQ(a.send(frame(0x100, 0)), SendResult::kBusOff);
  EXPECT_EQ(a.counters().tx_refused_bus_off, 1u);
  EXPECT_EQ(a.counters().bus_off_events, 1u);
  ASSERT_TRUE(a.restart());
  EXPECT_EQ(a.bus_state(), BusState::kErrorActive);
  EXPECT_EQ(a.send(frame(0x100, 0)), SendResult::kSent);
  EXPECT_EQ(a.counters().restarts, 1u);
  ReceivedFrame rx;
  EXPECT_TRUE(b.receive(rx));
}

TEST(HalInProcessBus, InvalidFrameIsAnErrorNotSent) {
  InProcessBus bus;
  CanPort& a = bus.open_port();
  CanPort& b = bus.open_port();
  can::CanFrame f = frame(0x800, 0);  // beyond 11 bits
  EXPECT_EQ(a.send(f), SendResult::kError);
  f = frame(0x100, 0);
  f.length = 9;
  EXPECT_EQ(a.send(f), SendResult::kError);
  ReceivedFrame rx;
  EXPECT_FALSE(b.receive(rx));
  EXPECT_EQ(a.counters().tx_errors, 2u);
}

TEST(HalInProcessBus, WaitReadableTimesOutAndWakes) {
  InProcessBus bus;
  CanPort& a = bus.open_port();
  CanPort& b = bus.open_port();
  EXPECT_FALSE(b.wait_readable(1000));
  a.send(frame(0x100, 0));
  EXPECT_TRUE(b.wait_readable(1000));
}

}  // namespace
}  // namespace needle::hal
