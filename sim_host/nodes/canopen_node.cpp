#include "sim_host/nodes/canopen_node.hpp"

#include "firmware/can/bus_layout.hpp"

namespace needle::sim {

using can::cia301::NmtCommand;
using can::cia301::NmtState;
namespace sdo = can::cia301::sdo;
namespace od = can::cia301::od;

CanOpenNode::CanOpenNode(std::uint8_t node, hal::CanPort& port) : node_(node), port_(port) {}

void CanOpenNode::send(const can::CanFrame& frame) {
  if (port_.send(frame) != hal::SendResult::kSent) ++counters_.tx_failures;
}

void CanOpenNode::send_heartbeat() {
  can::CanFrame f;
  if (can::encode(can::HeartbeatMessage{node_, nmt_}, f) == can::CodecStatus::kOk) send(f);
}

void CanOpenNode::send_emcy(std::uint16_t code, std::uint8_t detail) {
  can::EmergencyMessage m;
  m.node = node_;
  m.error_code = code;
  m.error_register = error_register();
  m.manufacturer[0] = detail;
  can::CanFrame f;
  if (can::encode(m, f) == can::CodecStatus::kOk) {
    send(f);
    ++counters_.emcy_sent;
  }
}

void CanOpenNode::power_on(double now_s) {
  on_reset_application();
  reset_communication(now_s);
}

void CanOpenNode::reset_communication(double now_s) {
  on_reset_communication();
  producer_heartbeat_ms_ = 0;
  consumer_heartbeat_ = 0;
  master_heard_ = master_lost_ = false;
  nmt_ = NmtState::kBootUp;
  send_heartbeat();  // boot-up message
  nmt_ = NmtState::kPreOperational;
  next_heartbeat_s_ = now_s;
}

void CanOpenNode::handle_nmt(const can::NmtMessage& m, double now_s) {
  if (m.node != 0 && m.node != node_) return;
  const NmtState before = nmt_;
  if (before == NmtState::kOperational && m.command != NmtCommand::kStart &&
      m.command != NmtCommand::kResetNode) {
    on_leave_operational(now_s);  // reset node is a power-on reset: disabled and braked anyway
  }
  switch (m.command) {
    case NmtCommand::kStart:
      nmt_ = NmtState::kOperational;
      break;
    case NmtCommand::kStop:
      nmt_ = NmtState::kStopped;
      break;
    case NmtCommand::kEnterPreOperational:
      nmt_ = NmtState::kPreOperational;
      break;
    case NmtCommand::kResetNode:
      power_on(now_s);
      return;
    case NmtCommand::kResetCommunication:
      reset_communication(now_s);
      return;
  }
  // The state change is announced at once (in addition to the periodic heartbeat).
  if (nmt_ != before && producer_heartbeat_ms_ != 0) send_heartbeat();
}

bool CanOpenNode::on_frame(const can::CanFrame& frame, double now_s) {
  const can::FrameAddress address = can::classify(frame.id);
  switch (address.kind) {
    case can::MessageKind::kNmt: {
      can::NmtMessage m;
      const can::CodecStatus s = can::decode(frame, m);
      if (s != can::CodecStatus::kOk) {
        counters_.rejects.count(s);
        return true;
      }
      handle_nmt(m, now_s);
      return true;
    }
    case can::MessageKind::kSync: {
      can::SyncMessage m;
      const can::CodecStatus s = can::decode(frame, m);
      if (s != can::CodecStatus::kOk) {
        counters_.rejects.count(s);
        return true;
      }
      if (nmt_ == NmtState::kOperational) on_sync(m.counter, now_s);
      return true;
    }
    case can::MessageKind::kSdoRequest: {
      if (address.node != node_) return false;
      can::SdoRequest m;
      const can::CodecStatus s = can::decode(frame, m);
      if (s != can::CodecStatus::kOk) {
        counters_.rejects.count(s);
        can::SdoResponse abort{node_,
                               can::SdoResponse::Kind::kAbort,
                               static_cast<std::uint16_t>(frame.data[1] | (frame.data[2] << 8)),
                               frame.data[3],
                               0,
                               sdo::kAbortUnknownCommand};
        can::CanFrame out;
        if (nmt_ != NmtState::kStopped && can::encode(abort, out) == can::CodecStatus::kOk)
          send(out);
        return true;
      }
      if (nmt_ != NmtState::kStopped) handle_sdo(m);
      return true;
    }
    case can::MessageKind::kHeartbeat: {
      const std::uint8_t watched = static_cast<std::uint8_t>((consumer_heartbeat_ >> 16) & 0x7F);
      if (address.node != watched || watched == 0) return false;
      can::HeartbeatMessage m;
      const can::CodecStatus s = can::decode(frame, m);
      if (s != can::CodecStatus::kOk) {
        counters_.rejects.count(s);
        return true;
      }
      master_heard_ = true;
      master_lost_ = false;
      master_last_s_ = now_s;
      return true;
    }
    case can::MessageKind::kDriveTorqueCommand:
    case can::MessageKind::kDrivePositionCommand:
      if (address.node != node_) return false;
      if (nmt_ != NmtState::kOperational) return true;  // PDOs are ignored outside operational
      return on_process_data(frame, now_s);
    default:
      return false;
  }
}

void CanOpenNode::on_time(double now_s) {
  if (producer_heartbeat_ms_ != 0 && now_s + 1e-9 >= next_heartbeat_s_) {
    send_heartbeat();
    next_heartbeat_s_ = now_s + producer_heartbeat_ms_ * 1e-3;
  }
  const std::uint32_t timeout_ms = consumer_heartbeat_ & 0xFFFF;
  if (master_heard_ && !master_lost_ && timeout_ms != 0 &&
      now_s - master_last_s_ > timeout_ms * 1e-3) {
    master_lost_ = true;
    ++counters_.master_heartbeat_timeouts;
    send_emcy(can::cia301::emcy::kHeartbeatError,
              static_cast<std::uint8_t>((consumer_heartbeat_ >> 16) & 0x7F));
    on_master_heartbeat_lost(now_s);
  }
  if (nmt_ == NmtState::kOperational) on_clock(now_s);
}

void CanOpenNode::handle_sdo(const can::SdoRequest& request) {
  can::SdoResponse response{
      node_, can::SdoResponse::Kind::kDownloadAck, request.index, request.subindex, 0, 0};
  std::uint32_t abort = 0;
  if (request.kind == can::SdoRequest::Kind::kUpload) {
    std::uint32_t value = 0;
    std::uint8_t size = 0;
    abort = read_object(request.index, request.subindex, value, size);
    response.kind = can::SdoResponse::Kind::kUploadData;
    response.size = size;
    response.value = value;
  } else {
    abort = write_object(request.index, request.subindex, request.value, request.size);
  }
  if (abort != 0) {
    ++counters_.sdo_aborts;
    response.kind = can::SdoResponse::Kind::kAbort;
    response.size = 0;
    response.value = abort;
  }
  can::CanFrame out;
  if (can::encode(response, out) == can::CodecStatus::kOk) send(out);
}

std::uint32_t CanOpenNode::read_object(std::uint16_t index, std::uint8_t sub, std::uint32_t& value,
                                       std::uint8_t& size) {
  if (index == od::kDeviceType && sub == 0) {
    value = device_type();
    size = 4;
    return 0;
  }
  if (index == od::kErrorRegister && sub == 0) {
    value = error_register();
    size = 1;
    return 0;
  }
  if (index == od::kProducerHeartbeatTime && sub == 0) {
    value = producer_heartbeat_ms_;
    size = 2;
    return 0;
  }
  if (index == od::kConsumerHeartbeatTime) {
    if (sub == 0) {
      value = 1;
      size = 1;
      return 0;
    }
    if (sub == 1) {
      value = consumer_heartbeat_;
      size = 4;
      return 0;
    }
    return sdo::kAbortNoSubindex;
  }
  return sdo::kAbortNoObject;
}

std::uint32_t CanOpenNode::write_object(std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                                        std::uint8_t size) {
  if (index == od::kDeviceType || index == od::kErrorRegister) return sdo::kAbortReadOnly;
  if (index == od::kProducerHeartbeatTime) {
    if (sub != 0) return sdo::kAbortNoSubindex;
    if (size != 2) return sdo::kAbortLengthMismatch;
    producer_heartbeat_ms_ = static_cast<std::uint16_t>(value);
    next_heartbeat_s_ = 0.0;
    return 0;
  }
  if (index == od::kConsumerHeartbeatTime) {
    if (sub != 1) return sub == 0 ? sdo::kAbortReadOnly : sdo::kAbortNoSubindex;
    if (size != 4) return sdo::kAbortLengthMismatch;
    if ((value >> 24) != 0 || ((value >> 16) & 0xFF) > can::cia301::kMaxNodeId)
      return sdo::kAbortValueRange;
    consumer_heartbeat_ = value;
    master_heard_ = master_lost_ = false;
    return 0;
  }
  return sdo::kAbortNoObject;
}

}  // namespace needle::sim
