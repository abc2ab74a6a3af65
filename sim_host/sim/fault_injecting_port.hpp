#pragma once
// Fault injection between the simulated nodes and the bus: a CanPort decorator that drops,
// delays, corrupts or duplicates frames by probability and/or time window, silences a node,
// puts foreign frames (e.g. an EMCY) on the bus, and forces this port bus-off.
//
// Relation to what exists: hal::InProcessBus has a per-bus hook (drop/duplicate/alter) and
// force_bus_off() for every port of an in-process bus. This decorator works on any port, so
// also on SocketCAN (lbr_sim on vcan0), adds schedules, delays and silencing, and is seeded.
// A drive that really faults (state machine to Fault, EMCY, error register) is
// sim::DriveNode::inject_fault (Simulator::raise_drive_fault); inject_emcy here only puts an
// EMCY frame on the bus, the drive's state unchanged (a spurious or foreign EMCY).
//
// Time: rules' windows and delays run on the clock given at construction (the node host's
// simulated time in lockstep, so faults are deterministic). Not thread-safe.
#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <random>
#include <vector>

#include "hal/port/can_port.hpp"

namespace needle::sim {

enum class FaultDirection : std::uint8_t { kSend, kReceive, kBoth };
enum class FaultAction : std::uint8_t { kDrop, kDelay, kCorrupt, kDuplicate };

struct FrameFault {
  FaultAction action = FaultAction::kDrop;
  FaultDirection direction = FaultDirection::kBoth;
  std::uint32_t id = 0;      // matches frames with (frame.id & mask) == (id & mask)
  std::uint32_t mask = 0;    // 0: every frame
  double probability = 1.0;  // per matching frame in the window
  double start_s = 0.0;      // active for start_s <= t < end_s
  double end_s = std::numeric_limits<double>::infinity();
  std::int64_t max_count = -1;    // stop after this many hits (-1: no limit)
  double delay_s = 0.0;           // kDelay: held back this long
  std::uint8_t corrupt_byte = 0;  // kCorrupt: data[byte] ^= xor_mask (byte < length, else the last)
  std::uint8_t corrupt_xor = 0x01;
};

struct FaultCounters {
  std::uint64_t dropped = 0, delayed = 0, corrupted = 0, duplicated = 0;
  std::uint64_t silenced = 0;  // frames of a silenced node not sent
  std::uint64_t injected = 0;  // frames put on the bus by inject()
  std::uint64_t refused_bus_off = 0;
  std::uint64_t spoofed = 0;  // rogue frames sent by spoof_drive_feedback / spoof_drive_command
};

class FaultInjectingPort final : public hal::CanPort {
 public:
  FaultInjectingPort(hal::CanPort& inner, std::function<double()> clock_s, std::uint64_t seed = 1);

  // Returns the rule's index (for hits()).
  std::size_t add_rule(const FrameFault& rule);
  void clear_rules();
  std::uint64_t hits(std::size_t rule) const { return rules_.at(rule).hits; }

  // Every frame node `node` (1..127) sends is swallowed (heartbeat, PDOs, EMCY, SDO answers):
  // the node looks dead to the master. NMT (0x000) and SYNC (0x080) are never silenced.
  void silence_node(std::uint8_t node, bool silent = true);
  bool silenced(std::uint8_t node) const;
  // Puts a frame on the bus now, bypassing the rules (an intruder, a spurious EMCY).
  hal::SendResult inject(const can::CanFrame& frame);
  hal::SendResult inject_emcy(std::uint8_t node, std::uint16_t error_code,
                              std::uint8_t error_register);
  // A rogue node on drive `node`'s TPDO1 identifier (spoofing): at every SYNC the nodes receive,
  // before the real drive answers, it sends a well-formed TPDO1 (valid CRC, the SYNC's counter)
  // copying the drive's last one with the position moved by offset_rad. false stops it.
  void spoof_drive_feedback(std::uint8_t node, bool active, double offset_rad = 0.01);
  // A rogue command sender on drive `node`'s RPDO1 (a second master): at every SYNC the nodes
  // receive, before the master answers, a well-formed RPDO1 (layout, range, the SYNC's counter,
  // "enable operation", torque_Nm) whose CRC is computed without the master's session identity,
  // which the rogue does not know. The nodes get it and it goes on the bus. false stops it.
  void spoof_drive_command(std::uint8_t node, bool active, double torque_Nm = 5.0);
  // This port refuses to send (kBusOff) until restart().
  void force_bus_off();
  // Sends the delayed frames that are due; the nodes' next send/receive/wait also does this.
  void flush_due();

  // hal::CanPort
  hal::SendResult send(const can::CanFrame& frame) override;
  bool receive(hal::ReceivedFrame& out) override;
  bool wait_readable(std::int64_t timeout_us) override;
  hal::BusState bus_state() const override;
  bool restart() override;
  const hal::PortCounters& counters() const override;

  const FaultCounters& fault_counters() const { return faults_; }

 private:
  struct Rule {
    FrameFault fault;
    std::uint64_t hits = 0;
  };
  struct Held {
    double due_s;
    hal::ReceivedFrame frame;
  };
  enum class Verdict { kPass, kDrop, kDelay, kDuplicate };
  // Applies the matching rules to `frame` (may corrupt it); delay_s is set for kDelay.
  Verdict judge(can::CanFrame& frame, bool sending, double& delay_s);
  hal::SendResult send_through(const can::CanFrame& frame);
  void spoof_after_sync(const can::CanFrame& sync);
  void spoof_command_after_sync(const can::CanFrame& sync);

  hal::CanPort& inner_;
  std::function<double()> clock_s_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> unit_{0.0, 1.0};
  std::vector<Rule> rules_;
  std::vector<bool> silenced_ = std::vector<bool>(128, false);
  std::deque<Held> held_tx_, held_rx_;  // in due order per direction (stable for equal delays)
  std::deque<hal::ReceivedFrame> duplicate_rx_;
  bool bus_off_ = false;
  std::uint8_t spoof_node_ = 0;  // 0: no spoofing
  double spoof_offset_rad_ = 0.0;
  std::uint8_t spoof_command_node_ = 0;  // 0: no rogue commands
  double spoof_torque_Nm_ = 0.0;
  std::vector<can::CanFrame> last_tpdo1_ = std::vector<can::CanFrame>(128);  // per node, as sent
  std::vector<bool> have_tpdo1_ = std::vector<bool>(128, false);
  FaultCounters faults_;
  std::uint64_t own_bus_off_events_ = 0, own_restarts_ = 0;
  mutable hal::PortCounters counters_;  // the inner port's, plus this port's bus-off events
};

}  // namespace needle::sim
