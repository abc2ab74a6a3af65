#pragma once
// The PDO mappings of the needle drives, as the master writes them by SDO (0x1600/0x1601/
// 0x1A00/0x1A01) and as a drive checks them: each PDO has exactly one layout (codec.hpp).
#include <cstdint>

#include "firmware/can/cia301.hpp"
#include "firmware/can/cia402.hpp"

namespace needle::can {

inline constexpr int kMaxMappingEntries = 8;

struct PdoMapping {
  std::uint16_t communication_index;  // 0x14xx / 0x18xx
  std::uint16_t mapping_index;        // 0x16xx / 0x1Axx
  std::uint32_t cob_base;             // + node
  std::uint8_t entry_count;
  std::uint32_t entries[kMaxMappingEntries];
};

namespace pdo {
using cia301::od::mapping_entry;
namespace o = cia402::od;

// RPDO1: controlword, target torque [0.001 Nm, 24 bit], counter, CRC = 7 bytes.
inline constexpr PdoMapping kTorqueCommand{
    cia301::od::kRpdo1Communication,
    cia301::od::kRpdo1Mapping,
    cia301::kRpdo1Base,
    4,
    {mapping_entry(o::kControlword, 0, 16), mapping_entry(o::kTargetTorqueMilliNm, 0, 24),
     mapping_entry(o::kE2eCounter, 0, 8), mapping_entry(o::kE2eCrc, 0, 8)}};
// RPDO2: controlword, target position [1e-6 rad], counter, CRC = 8 bytes.
inline constexpr PdoMapping kPositionCommand{
    cia301::od::kRpdo2Communication,
    cia301::od::kRpdo2Mapping,
    cia301::kRpdo2Base,
    4,
    {mapping_entry(o::kControlword, 0, 16), mapping_entry(o::kTargetPositionMicroRad, 0, 32),
     mapping_entry(o::kE2eCounter, 0, 8), mapping_entry(o::kE2eCrc, 0, 8)}};
// TPDO1: position [1e-6 rad], velocity [1e-3 rad/s], counter, CRC = 8 bytes.
inline constexpr PdoMapping kMotionFeedback{
    cia301::od::kTpdo1Communication,
    cia301::od::kTpdo1Mapping,
    cia301::kTpdo1Base,
    4,
    {mapping_entry(o::kPositionActualMicroRad, 0, 32),
     mapping_entry(o::kVelocityActualMilliRadPerS, 0, 16), mapping_entry(o::kE2eCounter, 0, 8),
     mapping_entry(o::kE2eCrc, 0, 8)}};
// TPDO2: statusword, torque [0.01 Nm], mode display, error register, counter, CRC = 8 bytes.
inline constexpr PdoMapping kStatusFeedback{
    cia301::od::kTpdo2Communication,
    cia301::od::kTpdo2Mapping,
    cia301::kTpdo2Base,
    6,
    {mapping_entry(o::kStatusword, 0, 16), mapping_entry(o::kTorqueActualCentiNm, 0, 16),
     mapping_entry(o::kModesOfOperationDisplay, 0, 8),
     mapping_entry(cia301::od::kErrorRegister, 0, 8), mapping_entry(o::kE2eCounter, 0, 8),
     mapping_entry(o::kE2eCrc, 0, 8)}};

inline constexpr const PdoMapping* kAll[4] = {&kTorqueCommand, &kPositionCommand, &kMotionFeedback,
                                              &kStatusFeedback};

// Sum of the mapped lengths in bytes.
constexpr int mapped_bytes(const PdoMapping& m) {
  int bits = 0;
  for (int i = 0; i < m.entry_count; ++i) bits += static_cast<int>(m.entries[i] & 0xFF);
  return bits / 8;
}
}  // namespace pdo

}  // namespace needle::can
