#pragma once
// End-to-end protection of the safety-relevant frames (AUTOSAR E2E profile 2 spirit, CiA 304
// SRDO intent): every protected frame carries an 8-bit counter and, in its last byte, a CRC-8
// over its COB-ID (the "data ID", so a frame that turns up on the wrong identifier fails) and
// all bytes before the CRC. The master's commands are keyed by a session identity
// (hal/dbc/PROTOCOL.md, "Master identity"): their CRC starts with the identity's 4 bytes, so a
// sender that does not know it produces CRC errors at the drives.
#include <cstddef>
#include <cstdint>

#include "firmware/can/can_frame.hpp"

namespace needle::can::e2e {

// CRC-8/AUTOSAR ("CRC-8H2F"): poly 0x2F, init 0xFF, no reflection, xorout 0xFF,
// check("123456789") = 0xDF. Hamming distance 4 up to 119 data bits (Koopman), i.e. every frame
// here (at most 16 + 56 protected bits).
std::uint8_t crc8_h2f(const std::uint8_t* bytes, std::size_t count);

// CRC of a protected frame: over the session identity (4 bytes, little endian; none when
// `session_identity` is 0), the COB-ID (2 bytes, little endian) and data[0..length-2].
std::uint8_t frame_crc(const CanFrame& frame, std::uint32_t session_identity = 0);

// Writes the CRC into the last data byte (length must be >= 2).
void protect(CanFrame& frame, std::uint32_t session_identity = 0);

// True when the last data byte holds the frame's CRC.
bool check(const CanFrame& frame, std::uint32_t session_identity = 0);

// The CRC register after the identity's 4 bytes: two identities with the same seed give the
// same CRC on every frame (32 bits fold into 8), so a drive refuses a new identity whose seed is
// the one it holds (a restarted master is then told apart from its predecessor with certainty).
std::uint8_t identity_seed(std::uint32_t session_identity);

}  // namespace needle::can::e2e
