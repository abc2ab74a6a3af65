#pragma once
// One classic CAN 2.0A frame (11-bit identifier, up to 8 data bytes). The only frame type on the
// needle bus: every encoder produces one, every decoder takes one (firmware, HAL and simulator).
#include <array>
#include <cstdint>

namespace needle::can {

inline constexpr std::uint32_t kMaxStandardId = 0x7FF;
inline constexpr std::uint8_t kMaxDataLength = 8;

struct CanFrame {
  std::uint32_t id = 0;                             // 11-bit COB-ID
  std::uint8_t length = 0;                          // DLC, 0..8
  std::array<std::uint8_t, kMaxDataLength> data{};  // bytes beyond `length` are zero

  friend bool operator==(const CanFrame& a, const CanFrame& b) {
    if (a.id != b.id || a.length != b.length) return false;
    for (std::uint8_t i = 0; i < a.length && i < kMaxDataLength; ++i) {
      if (a.data[i] != b.data[i]) return false;
    }
    return true;
  }
  friend bool operator!=(const CanFrame& a, const CanFrame& b) { return !(a == b); }
};

}  // namespace needle::can
