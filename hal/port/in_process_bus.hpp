#pragma once
// A CAN bus inside one process: every frame sent on one port reaches every other port (not the
// sender, as on a real bus without local echo), in order, with bounded receive queues whose
// overflow is counted. Thread-safe, so nodes may run on their own threads. A hook may drop,
// duplicate or alter frames, and the bus can be forced bus-off, for fault tests.
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <vector>

#include "hal/port/can_port.hpp"

namespace needle::hal {

class InProcessBus {
 public:
  enum class HookAction { kDeliver, kDrop, kDuplicate };
  // Sees every frame before delivery; may modify it.
  using Hook = std::function<HookAction(can::CanFrame&)>;

  explicit InProcessBus(std::size_t receive_queue_frames = 1024);
  ~InProcessBus();
  InProcessBus(const InProcessBus&) = delete;
  InProcessBus& operator=(const InProcessBus&) = delete;

  // A new port on the bus; it lives as long as the bus.
  CanPort& open_port();
  void set_hook(Hook hook);
  // Every port goes bus-off (sends refused) until it calls restart().
  void force_bus_off();
  // Monotonic time stamps for the frames (ns since the bus was made) unless set by the test.
  void set_clock(std::function<std::int64_t()> clock_ns);

 private:
  class Port;
  void deliver(const Port& sender, const can::CanFrame& frame);
  std::int64_t now_ns() const;

  mutable std::mutex mutex_;
  std::condition_variable readable_;
  std::vector<std::unique_ptr<Port>> ports_;
  std::size_t queue_limit_;
  Hook hook_;
  std::function<std::int64_t()> clock_ns_;
};

}  // namespace needle::hal
