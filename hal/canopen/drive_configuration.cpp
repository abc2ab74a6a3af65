#include "hal/canopen/drive_configuration.hpp"

#include <cmath>

#include "firmware/can/bus_layout.hpp"
#include "firmware/can/pdo_mapping.hpp"

namespace needle::hal {

namespace od = can::cia301::od;

namespace {
void map_pdo(std::vector<SdoWrite>& out, const can::PdoMapping& pdo, std::uint8_t node,
             bool enable) {
  const std::uint32_t cob_id = pdo.cob_base + node;
  out.push_back({pdo.communication_index, od::kPdoCobIdSub, 4, cob_id | od::kPdoCobIdInvalid});
  out.push_back({pdo.mapping_index, 0, 1, 0});
  for (std::uint8_t i = 0; i < pdo.entry_count; ++i) {
    out.push_back({pdo.mapping_index, static_cast<std::uint8_t>(i + 1), 4, pdo.entries[i]});
  }
  out.push_back({pdo.mapping_index, 0, 1, pdo.entry_count});
  out.push_back(
      {pdo.communication_index, od::kPdoTransmissionTypeSub, 1, od::kTransmissionSyncEvery});
  if (enable) out.push_back({pdo.communication_index, od::kPdoCobIdSub, 4, cob_id});
}
}  // namespace

std::vector<SdoWrite> drive_configuration(std::uint8_t node,
                                          const DriveConfigurationParameters& p) {
  std::vector<SdoWrite> out;
  out.push_back({can::cia402::od::kModesOfOperation, 0, 1,
                 static_cast<std::uint8_t>(static_cast<std::int8_t>(p.mode))});
  out.push_back({od::kSyncCounterOverflow, 0, 1, can::cia301::kSyncCounterOverflow});
  const bool torque_mode = p.mode == can::cia402::ModeOfOperation::kCyclicSynchronousTorque;
  map_pdo(out, can::pdo::kTorqueCommand, node, torque_mode);
  map_pdo(out, can::pdo::kPositionCommand, node, !torque_mode);
  map_pdo(out, can::pdo::kMotionFeedback, node, true);
  map_pdo(out, can::pdo::kStatusFeedback, node, true);
  if (p.max_torque_Nm > 0.0) {
    out.push_back(
        {can::cia402::od::kMaxTorqueCentiNm, 0, 2,
         static_cast<std::uint32_t>(std::lround(p.max_torque_Nm / can::scale::kTorque_Nm))});
  }
  out.push_back(
      {od::kConsumerHeartbeatTime, 1, 4,
       (static_cast<std::uint32_t>(p.master_node) << 16) | p.master_heartbeat_timeout_ms});
  out.push_back({od::kProducerHeartbeatTime, 0, 2, p.heartbeat_producer_ms});
  return out;
}

std::vector<SdoWrite> tracker_configuration(std::uint16_t heartbeat_producer_ms) {
  return {{od::kProducerHeartbeatTime, 0, 2, heartbeat_producer_ms}};
}

}  // namespace needle::hal
