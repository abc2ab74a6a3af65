#pragma once
// The SDO writes that configure one needle drive in pre-operational: mode of operation, the PDO
// mapping of firmware/can/pdo_mapping.hpp (disable, clear, map, count, transmission type,
// enable), heartbeat producer time and the consumer time for the master's heartbeat.
#include <cstdint>
#include <vector>

#include "firmware/can/cia402.hpp"

namespace needle::hal {

struct SdoWrite {
  std::uint16_t index;
  std::uint8_t subindex;
  std::uint8_t size;  // bytes
  std::uint32_t value;
};

struct DriveConfigurationParameters {
  can::cia402::ModeOfOperation mode = can::cia402::ModeOfOperation::kCyclicSynchronousTorque;
  std::uint16_t heartbeat_producer_ms = 50;
  std::uint16_t master_heartbeat_timeout_ms = 150;  // 3 master heartbeat periods
  std::uint8_t master_node = 0x7F;
  double max_torque_Nm = 0.0;  // 0: keep the drive's rated value
};

std::vector<SdoWrite> drive_configuration(std::uint8_t node,
                                          const DriveConfigurationParameters& parameters);

// The tracker gateway: heartbeat producer time only (its PDO layout is fixed).
std::vector<SdoWrite> tracker_configuration(std::uint16_t heartbeat_producer_ms);

}  // namespace needle::hal
