#pragma once
// Bit lengths of classic CAN 2.0A data frames, for the tests' bus-load figures (test_can_bus_load,
// test_hal_vcan_lockstep); the firmware itself never needs them. A frame is SOF, 11-bit ID, RTR,
// IDE, r0, DLC (4), data (8n), CRC (15) -- 34 + 8n bits subject to bit stuffing -- then CRC
// delimiter, ACK slot, ACK delimiter, EOF (7) and the 3-bit intermission: 13 more bits.
#include <cstdint>

#include "firmware/can/can_frame.hpp"

namespace needle::can {

// Without stuff bits: 47 + 8n.
constexpr int frame_bits_nominal(int length) { return 47 + 8 * length; }
// Worst case: one stuff bit per 4 bits after the first 5 of the stuffed region.
constexpr int frame_bits_worst_case(int length) {
  return frame_bits_nominal(length) + (34 + 8 * length - 1) / 4;
}

// The exact length of this frame on the wire: its stuffed region (with its real CRC-15) stuffed
// bit by bit, plus the fixed tail.
int frame_bits_exact(const CanFrame& frame);

// The CAN CRC-15 (poly 0x4599, init 0) of the frame's SOF..data bits.
std::uint16_t can_crc15(const CanFrame& frame);
// The same CRC over whole bytes, MSB first (CRC-15/CAN of the catalogues).
std::uint16_t can_crc15_bytes(const std::uint8_t* bytes, int count);

}  // namespace needle::can
