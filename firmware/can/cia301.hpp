#pragma once
// CiA 301 (CANopen application layer) constants used on the needle bus.
#include <cstdint>

namespace needle::can::cia301 {

// Function codes of the predefined connection set (COB-ID = function code + node-ID).
inline constexpr std::uint32_t kNmtCobId = 0x000;
inline constexpr std::uint32_t kSyncCobId = 0x080;
inline constexpr std::uint32_t kEmcyBase = 0x080;
inline constexpr std::uint32_t kTpdo1Base = 0x180;
inline constexpr std::uint32_t kRpdo1Base = 0x200;
inline constexpr std::uint32_t kTpdo2Base = 0x280;
inline constexpr std::uint32_t kRpdo2Base = 0x300;
inline constexpr std::uint32_t kTpdo3Base = 0x380;
inline constexpr std::uint32_t kTpdo4Base = 0x480;
inline constexpr std::uint32_t kSdoTxBase = 0x580;  // server -> client (responses)
inline constexpr std::uint32_t kSdoRxBase = 0x600;  // client -> server (requests)
inline constexpr std::uint32_t kHeartbeatBase = 0x700;

inline constexpr std::uint8_t kMinNodeId = 1;
inline constexpr std::uint8_t kMaxNodeId = 127;

// NMT command specifiers (byte 0 of the NMT frame; byte 1 is the node-ID, 0 = all nodes).
enum class NmtCommand : std::uint8_t {
  kStart = 0x01,
  kStop = 0x02,
  kEnterPreOperational = 0x80,
  kResetNode = 0x81,
  kResetCommunication = 0x82,
};

// NMT states as carried by the heartbeat (byte 0 of 0x700+n).
enum class NmtState : std::uint8_t {
  kBootUp = 0x00,
  kStopped = 0x04,
  kOperational = 0x05,
  kPreOperational = 0x7F,
};

// SYNC counter overflow value (object 0x1019): the counter runs 1..240 (CiA 301 maximum).
inline constexpr std::uint8_t kSyncCounterOverflow = 240;
inline constexpr std::uint8_t next_sync_counter(std::uint8_t counter) {
  return counter >= kSyncCounterOverflow ? 1 : static_cast<std::uint8_t>(counter + 1);
}

// Expedited SDO command bytes (byte 0 of 0x600+n / 0x580+n frames).
namespace sdo {
inline constexpr std::uint8_t kDownloadRequest4 = 0x23;  // initiate download, expedited, 4 bytes
inline constexpr std::uint8_t kDownloadRequest3 = 0x27;
inline constexpr std::uint8_t kDownloadRequest2 = 0x2B;
inline constexpr std::uint8_t kDownloadRequest1 = 0x2F;
inline constexpr std::uint8_t kDownloadResponse = 0x60;
inline constexpr std::uint8_t kUploadRequest = 0x40;
inline constexpr std::uint8_t kUploadResponse4 = 0x43;
inline constexpr std::uint8_t kUploadResponse3 = 0x47;
inline constexpr std::uint8_t kUploadResponse2 = 0x4B;
inline constexpr std::uint8_t kUploadResponse1 = 0x4F;
inline constexpr std::uint8_t kAbort = 0x80;

// Abort codes (CiA 301 table 22) the needle nodes use.
inline constexpr std::uint32_t kAbortTimeout = 0x05040000;
inline constexpr std::uint32_t kAbortUnknownCommand = 0x05040001;
inline constexpr std::uint32_t kAbortReadOnly = 0x06010002;
inline constexpr std::uint32_t kAbortWriteOnly = 0x06010001;
inline constexpr std::uint32_t kAbortNoObject = 0x06020000;
inline constexpr std::uint32_t kAbortCannotMap = 0x06040041;
inline constexpr std::uint32_t kAbortPdoLengthExceeded = 0x06040042;
inline constexpr std::uint32_t kAbortLengthMismatch = 0x06070010;
inline constexpr std::uint32_t kAbortNoSubindex = 0x06090011;
inline constexpr std::uint32_t kAbortValueRange = 0x06090030;
inline constexpr std::uint32_t kAbortDeviceState = 0x08000022;
}  // namespace sdo

// Object dictionary indices (communication profile area).
namespace od {
inline constexpr std::uint16_t kDeviceType = 0x1000;
inline constexpr std::uint16_t kErrorRegister = 0x1001;
inline constexpr std::uint16_t kConsumerHeartbeatTime = 0x1016;  // sub 1: (node << 16) | ms
inline constexpr std::uint16_t kProducerHeartbeatTime = 0x1017;  // ms
inline constexpr std::uint16_t kSyncCounterOverflow = 0x1019;
inline constexpr std::uint16_t kRpdo1Communication = 0x1400;
inline constexpr std::uint16_t kRpdo2Communication = 0x1401;
inline constexpr std::uint16_t kRpdo1Mapping = 0x1600;
inline constexpr std::uint16_t kRpdo2Mapping = 0x1601;
inline constexpr std::uint16_t kTpdo1Communication = 0x1800;
inline constexpr std::uint16_t kTpdo2Communication = 0x1801;
inline constexpr std::uint16_t kTpdo1Mapping = 0x1A00;
inline constexpr std::uint16_t kTpdo2Mapping = 0x1A01;
inline constexpr std::uint8_t kPdoCobIdSub = 1;
inline constexpr std::uint8_t kPdoTransmissionTypeSub = 2;
inline constexpr std::uint32_t kPdoCobIdInvalid = 0x80000000u;  // bit 31: PDO disabled
inline constexpr std::uint8_t kTransmissionSyncEvery = 1;       // synchronous, every SYNC
// Mapping entry: (index << 16) | (sub << 8) | length in bits.
inline constexpr std::uint32_t mapping_entry(std::uint16_t index, std::uint8_t sub,
                                             std::uint8_t bits) {
  return (static_cast<std::uint32_t>(index) << 16) | (static_cast<std::uint32_t>(sub) << 8) | bits;
}
}  // namespace od

// Emergency error codes (CiA 301 table 21, CiA 402 annex) the needle nodes raise.
namespace emcy {
inline constexpr std::uint16_t kNoError = 0x0000;  // error reset
inline constexpr std::uint16_t kGenericError = 0x1000;
inline constexpr std::uint16_t kContinuousOverCurrent = 0x2310;
inline constexpr std::uint16_t kCanOverrun = 0x8110;
inline constexpr std::uint16_t kCanErrorPassive = 0x8120;
inline constexpr std::uint16_t kHeartbeatError = 0x8130;  // life guard / heartbeat consumer
inline constexpr std::uint16_t kRecoveredFromBusOff = 0x8140;
inline constexpr std::uint16_t kPdoLengthError = 0x8210;
inline constexpr std::uint16_t kProtocolError =
    0x8200;  // E2E counter/CRC failures (byte 3 says which)
inline constexpr std::uint16_t kFollowingError = 0x8611;
inline constexpr std::uint16_t kPositionLimit = 0xFF01;   // manufacturer specific: software limit
inline constexpr std::uint16_t kCommandTimeout = 0xFF02;  // manufacturer specific: no fresh command
inline constexpr std::uint16_t kSyncTimeout = 0xFF03;     // manufacturer specific: no SYNC in time
}  // namespace emcy

}  // namespace needle::can::cia301
