#include "sim_host/sim/fault_injecting_port.hpp"

#include <algorithm>
#include <stdexcept>

#include "firmware/can/cia402.hpp"
#include "firmware/can/codec.hpp"

namespace needle::sim {

FaultInjectingPort::FaultInjectingPort(hal::CanPort& inner, std::function<double()> clock_s,
                                       std::uint64_t seed)
    : inner_(inner), clock_s_(std::move(clock_s)), rng_(seed) {
  if (!clock_s_) throw std::invalid_argument("fault port: a clock is required");
}

std::size_t FaultInjectingPort::add_rule(const FrameFault& rule) {
  if (!(rule.probability >= 0.0 && rule.probability <= 1.0))
    throw std::invalid_argument("fault rule: probability must be in [0, 1]");
  if (!(rule.start_s <= rule.end_s))
    throw std::invalid_argument("fault rule: start_s must not be after end_s");
  if (rule.action == FaultAction::kDelay && !(rule.delay_s > 0.0))
    throw std::invalid_argument("fault rule: delay_s must be > 0");
  rules_.push_back(Rule{rule, 0});
  return rules_.size() - 1;
}

void FaultInjectingPort::clear_rules() { rules_.clear(); }

void FaultInjectingPort::silence_node(std::uint8_t node, bool silent) {
  if (node == 0 || node > 127) throw std::invalid_argument("fault port: node must be 1..127");
  silenced_[node] = silent;
}

void FaultInjectingPort::spoof_drive_feedback(std::uint8_t node, bool active, double offset_rad) {
  if (node == 0 || node > 127) throw std::invalid_argument("fault port: node must be 1..127");
  spoof_node_ = active ? node : 0;
  spoof_offset_rad_ = offset_rad;
}

void FaultInjectingPort::spoof_drive_command(std::uint8_t node, bool active, double torque_Nm) {
  if (node == 0 || node > 127) throw std::invalid_argument("fault port: node must be 1..127");
  spoof_command_node_ = active ? node : 0;
  spoof_torque_Nm_ = torque_Nm;
}

void FaultInjectingPort::spoof_command_after_sync(const can::CanFrame& sync) {
  can::SyncMessage s;
  can::CanFrame rogue;
  if (spoof_command_node_ == 0 || can::decode(sync, s) != can::CodecStatus::kOk) return;
  const can::DriveTorqueCommand m{spoof_command_node_, can::cia402::cw::kCmdEnableOperation,
                                  spoof_torque_Nm_, s.counter};
  if (can::encode(m, rogue) != can::CodecStatus::kOk) return;  // plain CRC: no identity
  ++faults_.spoofed;
  duplicate_rx_.push_back(hal::ReceivedFrame{rogue, 0});  // the nodes get it first
  send_through(rogue);                                    // and the master sees it
}

void FaultInjectingPort::spoof_after_sync(const can::CanFrame& sync) {
  spoof_command_after_sync(sync);
  if (spoof_node_ == 0 || !have_tpdo1_[spoof_node_]) return;
  can::SyncMessage s;
  can::DriveMotionFeedback m;
  if (can::decode(sync, s) != can::CodecStatus::kOk ||
      can::decode(last_tpdo1_[spoof_node_], m) != can::CodecStatus::kOk)
    return;
  m.sync_counter = s.counter;
  m.position_rad += spoof_offset_rad_;
  can::CanFrame rogue;
  if (can::encode(m, rogue) != can::CodecStatus::kOk) return;
  ++faults_.spoofed;
  send_through(rogue);
}

bool FaultInjectingPort::silenced(std::uint8_t node) const { return node < 128 && silenced_[node]; }

FaultInjectingPort::Verdict FaultInjectingPort::judge(can::CanFrame& frame, bool sending,
                                                      double& delay_s) {
  const double now = clock_s_();
  Verdict verdict = Verdict::kPass;
  for (Rule& r : rules_) {
    const FrameFault& f = r.fault;
    if (f.direction == FaultDirection::kSend && !sending) continue;
    if (f.direction == FaultDirection::kReceive && sending) continue;
    if ((frame.id & f.mask) != (f.id & f.mask)) continue;
    if (!(now >= f.start_s && now < f.end_s)) continue;
    if (f.max_count >= 0 && r.hits >= static_cast<std::uint64_t>(f.max_count)) continue;
    if (f.probability < 1.0 && !(unit_(rng_) < f.probability)) continue;
    ++r.hits;
    switch (f.action) {
      case FaultAction::kDrop:
        ++faults_.dropped;
        return Verdict::kDrop;
      case FaultAction::kCorrupt: {
        if (frame.length == 0) break;
        const std::uint8_t byte =
            std::min<std::uint8_t>(f.corrupt_byte, static_cast<std::uint8_t>(frame.length - 1));
        frame.data[byte] ^= f.corrupt_xor;
        ++faults_.corrupted;
        break;
      }
      case FaultAction::kDelay:
        if (verdict == Verdict::kPass) {
          verdict = Verdict::kDelay;
          delay_s = f.delay_s;
          ++faults_.delayed;
        }
        break;
      case FaultAction::kDuplicate:
        if (verdict == Verdict::kPass) {
          verdict = Verdict::kDuplicate;
          ++faults_.duplicated;
        }
        break;
    }
  }
  return verdict;
}

hal::SendResult FaultInjectingPort::send_through(const can::CanFrame& frame) {
  if (bus_off_) {
    ++faults_.refused_bus_off;
    return hal::SendResult::kBusOff;
  }
  return inner_.send(frame);
}

void FaultInjectingPort::flush_due() {
  const double now = clock_s_();
  while (!held_tx_.empty() && held_tx_.front().due_s <= now) {
    send_through(held_tx_.front().frame.frame);
    held_tx_.pop_front();
  }
}

hal::SendResult FaultInjectingPort::send(const can::CanFrame& original) {
  flush_due();
  if (bus_off_) {
    ++faults_.refused_bus_off;
    return hal::SendResult::kBusOff;
  }
  const std::uint8_t node = static_cast<std::uint8_t>(original.id & 0x7F);
  if (original.id >= 0x181 && original.id <= 0x1FF) {  // TPDO1: what a rogue would copy
    last_tpdo1_[node] = original;
    have_tpdo1_[node] = true;
  }
  if (original.id != 0x000 && original.id != 0x080 && silenced_[node]) {
    ++faults_.silenced;
    return hal::SendResult::kSent;  // the node believes it sent
  }
  can::CanFrame frame = original;
  double delay_s = 0.0;
  switch (judge(frame, true, delay_s)) {
    case Verdict::kDrop:
      return hal::SendResult::kSent;  // lost on the wire: the sender cannot tell
    case Verdict::kDelay: {
      const double due = clock_s_() + delay_s;
      hal::ReceivedFrame held{frame, 0};
      const auto at = std::upper_bound(held_tx_.begin(), held_tx_.end(), due,
                                       [](double d, const Held& h) { return d < h.due_s; });
      held_tx_.insert(at, Held{due, held});
      return hal::SendResult::kSent;
    }
    case Verdict::kDuplicate: {
      const hal::SendResult first = send_through(frame);
      send_through(frame);
      return first;
    }
    case Verdict::kPass:
      break;
  }
  return send_through(frame);
}

bool FaultInjectingPort::receive(hal::ReceivedFrame& out) {
  flush_due();
  const double now = clock_s_();
  if (!duplicate_rx_.empty()) {
    out = duplicate_rx_.front();
    duplicate_rx_.pop_front();
    return true;
  }
  if (!held_rx_.empty() && held_rx_.front().due_s <= now) {
    out = held_rx_.front().frame;
    held_rx_.pop_front();
    return true;
  }
  for (int guard = 0; guard < 1024; ++guard) {
    hal::ReceivedFrame rx;
    if (!inner_.receive(rx)) return false;
    double delay_s = 0.0;
    switch (judge(rx.frame, false, delay_s)) {
      case Verdict::kDrop:
        continue;
      case Verdict::kDelay: {
        const double due = now + delay_s;
        const auto at = std::upper_bound(held_rx_.begin(), held_rx_.end(), due,
                                         [](double d, const Held& h) { return d < h.due_s; });
        held_rx_.insert(at, Held{due, rx});
        continue;
      }
      case Verdict::kDuplicate:
        duplicate_rx_.push_back(rx);
        break;
      case Verdict::kPass:
        break;
    }
    if (rx.frame.id == 0x080) spoof_after_sync(rx.frame);  // the rogue answers first
    out = rx;
    return true;
  }
  return false;
}

bool FaultInjectingPort::wait_readable(std::int64_t timeout_us) {
  flush_due();
  if (!duplicate_rx_.empty()) return true;
  if (!held_rx_.empty() && held_rx_.front().due_s <= clock_s_()) return true;
  return inner_.wait_readable(timeout_us);
}

hal::BusState FaultInjectingPort::bus_state() const {
  return bus_off_ ? hal::BusState::kBusOff : inner_.bus_state();
}

void FaultInjectingPort::force_bus_off() {
  if (!bus_off_) ++own_bus_off_events_;
  bus_off_ = true;
  held_tx_.clear();  // a controller going bus-off loses its transmit queue
}

bool FaultInjectingPort::restart() {
  if (bus_off_) ++own_restarts_;
  bus_off_ = false;
  return inner_.restart();
}

const hal::PortCounters& FaultInjectingPort::counters() const {
  counters_ = inner_.counters();
  counters_.tx_refused_bus_off += faults_.refused_bus_off;
  counters_.bus_off_events += own_bus_off_events_;
  counters_.restarts += own_restarts_;
  return counters_;
}

hal::SendResult FaultInjectingPort::inject(const can::CanFrame& frame) {
  ++faults_.injected;
  return send_through(frame);
}

hal::SendResult FaultInjectingPort::inject_emcy(std::uint8_t node, std::uint16_t error_code,
                                                std::uint8_t error_register) {
  can::EmergencyMessage m;
  m.node = node;
  m.error_code = error_code;
  m.error_register = error_register;
  can::CanFrame f;
  if (can::encode(m, f) != can::CodecStatus::kOk) return hal::SendResult::kError;
  return inject(f);
}

}  // namespace needle::sim
