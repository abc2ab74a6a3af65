#pragma once
// The shape of one frame's layout as the generator writes it (codegen/can/frame_table.json ->
// firmware/can/generated/needle_bus_layout.hpp): Intel byte order signals, each with its
// factor and the physical range the codec accepts when it encodes and when it decodes.
#include <array>
#include <cstddef>
#include <cstdint>

namespace needle::can {

enum class SignalRole : std::uint8_t {
  kValue,     // a physical value (or an integer when the factor is 1)
  kCounter,   // E2E counter: checked before the values on encode, after them on decode
  kCrc,       // E2E CRC in the last byte (firmware/can/e2e.hpp), written by the codec
  kReserved,  // must be zero; a set bit is kReservedBitsSet
};

struct SignalLayout {
  std::uint8_t start_bit;
  std::uint8_t length;
  bool is_signed;
  SignalRole role;
  double factor;      // physical value of one raw unit
  double accept_min;  // smallest physical value accepted
  double accept_max;  // largest physical value accepted
  bool saturate;      // an accepted value beyond the raw range is clamped (quaternion +1)
};

template <std::size_t N>
struct FrameLayout {
  std::uint32_t function_code;  // COB-ID of node 0
  std::uint8_t length;
  // Nodes signal_codec::pack accepts: the drives, the tracker, 0 for NMT and SYNC; 0..127 for
  // frames every node has (EMCY, SDO, heartbeat), whose identifier the codec checks with
  // classify().
  std::uint8_t first_node, last_node;
  // The CRC is keyed by the master's session identity (firmware/can/e2e.hpp): the commands.
  bool session_keyed;
  std::array<SignalLayout, N> signals;
};

}  // namespace needle::can
