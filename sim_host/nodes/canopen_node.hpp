#pragma once
// CiA 301 behaviour every simulated node shares: NMT state machine with boot-up message,
// expedited SDO server over a small object dictionary, heartbeat producer (0x1017) and consumer
// of the master's heartbeat (0x1016), EMCY production. Drives and the tracker derive from it.
#include <cstdint>

#include "firmware/can/can_frame.hpp"
#include "firmware/can/cia301.hpp"
#include "firmware/can/codec.hpp"
#include "hal/port/can_port.hpp"

namespace needle::sim {

struct NodeCounters {
  can::RejectCounters rejects;        // frames for this node that failed decoding or E2E checks
  std::uint32_t missed_commands = 0;  // SYNC periods without a fresh command (drives)
  std::uint32_t emcy_sent = 0;
  std::uint32_t sdo_aborts = 0;
  std::uint32_t master_heartbeat_timeouts = 0;
  std::uint32_t tx_failures = 0;
};

class CanOpenNode {
 public:
  CanOpenNode(std::uint8_t node, hal::CanPort& port);
  virtual ~CanOpenNode() = default;
  CanOpenNode(const CanOpenNode&) = delete;
  CanOpenNode& operator=(const CanOpenNode&) = delete;

  // Power on: initialisation, boot-up message, pre-operational.
  void power_on(double now_s);
  // Offers a received frame; returns true if this node consumed it.
  bool on_frame(const can::CanFrame& frame, double now_s);
  // Heartbeat production and consumption, and the node's own watchdogs (on_clock); call at
  // least once per period, with or without SYNC.
  void on_time(double now_s);

  std::uint8_t node() const { return node_; }
  can::cia301::NmtState nmt_state() const { return nmt_; }
  const NodeCounters& counters() const { return counters_; }

 protected:
  // Object dictionary of the derived node; return 0 or an SDO abort code.
  virtual std::uint32_t read_object(std::uint16_t index, std::uint8_t sub, std::uint32_t& value,
                                    std::uint8_t& size);
  virtual std::uint32_t write_object(std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                                     std::uint8_t size);
  virtual void on_sync(std::uint8_t /*counter*/, double /*now_s*/) {}
  virtual bool on_process_data(const can::CanFrame& /*frame*/, double /*now_s*/) { return false; }
  virtual void on_reset_communication() {}
  virtual void on_reset_application() {}
  virtual void on_master_heartbeat_lost(double /*now_s*/) {}
  // An NMT command takes the node out of Operational (stop, pre-operational, reset
  // communication), called before the change: a drive must not keep its torque without PDOs.
  virtual void on_leave_operational(double /*now_s*/) {}
  // The node's own clock, every on_time() in operational (watchdogs that must not wait for SYNC).
  virtual void on_clock(double /*now_s*/) {}
  virtual std::uint32_t device_type() const = 0;
  virtual std::uint8_t error_register() const { return 0; }

  void send(const can::CanFrame& frame);
  void send_emcy(std::uint16_t code, std::uint8_t detail);
  void send_heartbeat();

  NodeCounters counters_;

 private:
  void handle_nmt(const can::NmtMessage& message, double now_s);
  void handle_sdo(const can::SdoRequest& request);
  void reset_communication(double now_s);

  std::uint8_t node_;
  hal::CanPort& port_;
  can::cia301::NmtState nmt_ = can::cia301::NmtState::kBootUp;
  std::uint16_t producer_heartbeat_ms_ = 0;
  double next_heartbeat_s_ = 0.0;
  std::uint32_t consumer_heartbeat_ = 0;  // (node << 16) | ms
  bool master_heard_ = false;
  bool master_lost_ = false;
  double master_last_s_ = 0.0;
};

}  // namespace needle::sim
