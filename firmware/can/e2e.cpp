#include "firmware/can/e2e.hpp"

namespace needle::can::e2e {
namespace {

std::uint8_t crc8_h2f_update(std::uint8_t crc, std::uint8_t byte) {
  crc = static_cast<std::uint8_t>(crc ^ byte);
  for (int bit = 0; bit < 8; ++bit) {
    crc = (crc & 0x80u) != 0 ? static_cast<std::uint8_t>((crc << 1) ^ 0x2Fu)
                             : static_cast<std::uint8_t>(crc << 1);
  }
  return crc;
}

std::uint8_t start(std::uint32_t session_identity) {
  std::uint8_t crc = 0xFF;
  if (session_identity == 0) return crc;
  for (int i = 0; i < 4; ++i)
    crc = crc8_h2f_update(crc, static_cast<std::uint8_t>(session_identity >> (8 * i)));
  return crc;
}

}  // namespace

std::uint8_t identity_seed(std::uint32_t session_identity) { return start(session_identity); }

std::uint8_t crc8_h2f(const std::uint8_t* bytes, std::size_t count) {
  std::uint8_t crc = 0xFF;
  for (std::size_t i = 0; i < count; ++i) crc = crc8_h2f_update(crc, bytes[i]);
  return static_cast<std::uint8_t>(crc ^ 0xFF);
}

std::uint8_t frame_crc(const CanFrame& frame, std::uint32_t session_identity) {
  std::uint8_t crc = start(session_identity);
  crc = crc8_h2f_update(crc, static_cast<std::uint8_t>(frame.id & 0xFF));
  crc = crc8_h2f_update(crc, static_cast<std::uint8_t>((frame.id >> 8) & 0x07));
  const std::uint8_t protected_bytes = frame.length >= 1 && frame.length <= kMaxDataLength
                                           ? static_cast<std::uint8_t>(frame.length - 1)
                                           : 0;
  for (std::uint8_t i = 0; i < protected_bytes; ++i) crc = crc8_h2f_update(crc, frame.data[i]);
  return static_cast<std::uint8_t>(crc ^ 0xFF);
}

void protect(CanFrame& frame, std::uint32_t session_identity) {
  if (frame.length < 2 || frame.length > kMaxDataLength) return;
  frame.data[frame.length - 1] = frame_crc(frame, session_identity);
}

bool check(const CanFrame& frame, std::uint32_t session_identity) {
  if (frame.length < 2 || frame.length > kMaxDataLength) return false;
  return frame.data[frame.length - 1] == frame_crc(frame, session_identity);
}

}  // namespace needle::can::e2e
