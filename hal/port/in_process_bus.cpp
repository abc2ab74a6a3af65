#include "hal/port/in_process_bus.hpp"

#include <chrono>

namespace needle::hal {

class InProcessBus::Port final : public CanPort {
 public:
  explicit Port(InProcessBus& bus) : bus_(bus) {}

  SendResult send(const can::CanFrame& frame) override {
    {
      std::lock_guard<std::mutex> lock(bus_.mutex_);
      if (bus_off_) {
        ++counters_.tx_refused_bus_off;
        return SendResult::kBusOff;
      }
      if (frame.id > can::kMaxStandardId || frame.length > can::kMaxDataLength) {
        ++counters_.tx_errors;
        return SendResult::kError;
      }
      ++counters_.tx_frames;
      bus_.deliver(*this, frame);
    }
    bus_.readable_.notify_all();
    return SendResult::kSent;
  }

  bool receive(ReceivedFrame& out) override {
    std::lock_guard<std::mutex> lock(bus_.mutex_);
    if (queue_.empty()) return false;
    out = queue_.front();
    queue_.pop_front();
    ++counters_.rx_frames;
    return true;
  }

  bool wait_readable(std::int64_t timeout_us) override {
    std::unique_lock<std::mutex> lock(bus_.mutex_);
    return bus_.readable_.wait_for(lock, std::chrono::microseconds(timeout_us),
                                   [&] { return !queue_.empty(); });
  }

  BusState bus_state() const override {
    std::lock_guard<std::mutex> lock(bus_.mutex_);
    return bus_off_ ? BusState::kBusOff : BusState::kErrorActive;
  }

  bool restart() override {
    std::lock_guard<std::mutex> lock(bus_.mutex_);
    if (bus_off_) ++counters_.restarts;
    bus_off_ = false;
    return true;
  }

  const PortCounters& counters() const override { return counters_; }

 private:
  friend class InProcessBus;
  InProcessBus& bus_;
  std::deque<ReceivedFrame> queue_;
  PortCounters counters_;
  bool bus_off_ = false;
};

InProcessBus::InProcessBus(std::size_t receive_queue_frames) : queue_limit_(receive_queue_frames) {}
InProcessBus::~InProcessBus() = default;

CanPort& InProcessBus::open_port() {
  std::lock_guard<std::mutex> lock(mutex_);
  ports_.push_back(std::make_unique<Port>(*this));
  return *ports_.back();
}

void InProcessBus::set_hook(Hook hook) {
  std::lock_guard<std::mutex> lock(mutex_);
  hook_ = std::move(hook);
}

void InProcessBus::set_clock(std::function<std::int64_t()> clock_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  clock_ns_ = std::move(clock_ns);
}

void InProcessBus::force_bus_off() {
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto& port : ports_) {
    if (!port->bus_off_) ++port->counters_.bus_off_events;
    port->bus_off_ = true;
  }
}

std::int64_t InProcessBus::now_ns() const {
  if (clock_ns_) return clock_ns_();
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

void InProcessBus::deliver(const Port& sender, const can::CanFrame& original) {  // mutex held
  can::CanFrame frame = original;
  HookAction action = hook_ ? hook_(frame) : HookAction::kDeliver;
  if (action == HookAction::kDrop) return;
  const int copies = action == HookAction::kDuplicate ? 2 : 1;
  const std::int64_t stamp = now_ns();
  for (auto& port : ports_) {
    if (port.get() == &sender) continue;
    for (int i = 0; i < copies; ++i) {
      if (port->queue_.size() >= queue_limit_) {
        ++port->counters_.rx_dropped;
        continue;
      }
      port->queue_.push_back(ReceivedFrame{frame, stamp});
    }
  }
}

}  // namespace needle::hal
