#include "tests/support/can_bus_load.hpp"

namespace needle::can {
namespace {

// The 19 + 8n bits from SOF to the end of the data field, then the 15 CRC bits, MSB first.
struct FrameBits {
  std::uint8_t bit[19 + 64 + 15] = {};
  int count = 0;
  void push(std::uint32_t value, int width) {
    for (int i = width - 1; i >= 0; --i)
      bit[count++] = static_cast<std::uint8_t>((value >> i) & 1u);
  }
};

FrameBits header_and_data(const CanFrame& frame) {
  FrameBits bits;
  const int length = frame.length <= kMaxDataLength ? frame.length : kMaxDataLength;
  bits.push(0, 1);                   // SOF (dominant)
  bits.push(frame.id & 0x7FF, 11);   // identifier
  bits.push(0, 1);                   // RTR: data frame
  bits.push(0, 1);                   // IDE: standard
  bits.push(0, 1);                   // r0
  bits.push(frame.length & 0xF, 4);  // DLC
  for (int i = 0; i < length; ++i) bits.push(frame.data[static_cast<std::size_t>(i)], 8);
  return bits;
}

std::uint16_t crc15_of(const FrameBits& bits) {
  std::uint16_t crc = 0;
  for (int i = 0; i < bits.count; ++i) {
    const bool next = (bits.bit[i] != 0) != ((crc >> 14) & 1u);
    crc = static_cast<std::uint16_t>((crc << 1) & 0x7FFF);
    if (next) crc = static_cast<std::uint16_t>(crc ^ 0x4599);
  }
  return crc;
}

}  // namespace

std::uint16_t can_crc15(const CanFrame& frame) { return crc15_of(header_and_data(frame)); }

std::uint16_t can_crc15_bytes(const std::uint8_t* bytes, int count) {
  std::uint16_t crc = 0;
  for (int i = 0; i < count; ++i) {
    for (int b = 7; b >= 0; --b) {
      const bool next = (((bytes[i] >> b) & 1u) != 0) != (((crc >> 14) & 1u) != 0);
      crc = static_cast<std::uint16_t>((crc << 1) & 0x7FFF);
      if (next) crc = static_cast<std::uint16_t>(crc ^ 0x4599);
    }
  }
  return crc;
}

int frame_bits_exact(const CanFrame& frame) {
  FrameBits bits = header_and_data(frame);
  const std::uint16_t crc = crc15_of(bits);
  bits.push(crc, 15);
  int stuff_bits = 0;
  int run = 0;
  std::uint8_t level = 2;  // none yet
  for (int i = 0; i < bits.count; ++i) {
    if (bits.bit[i] == level) {
      ++run;
    } else {
      level = bits.bit[i];
      run = 1;
    }
    if (run == 5) {  // a complementary stuff bit follows and starts a new run
      ++stuff_bits;
      level = static_cast<std::uint8_t>(1 - level);
      run = 1;
    }
  }
  return bits.count + stuff_bits + 13;
}

}  // namespace needle::can
