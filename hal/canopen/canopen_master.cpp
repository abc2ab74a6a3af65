#include "hal/canopen/canopen_master.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <random>

#include "firmware/can/bus_layout.hpp"

namespace needle::hal {

using can::CodecStatus;
using can::MessageKind;
using can::cia301::NmtState;
using can::cia402::DriveState;

namespace {
double wall_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
std::int64_t remaining_us(double deadline_s) {
  const double left = deadline_s - wall_s();
  return left <= 0.0 ? 0 : static_cast<std::int64_t>(left * 1e6);
}
// Decodes a received frame; a frame that does not decode is counted as a reject (false).
template <typename Message>
bool decoded_or_rejected(const can::CanFrame& frame, Message& message, MasterCounters& counters) {
  const CodecStatus s = can::decode(frame, message);
  if (s == CodecStatus::kOk) return true;
  counters.rejects.count(s);
  return false;
}
}  // namespace

CanOpenMaster::CanOpenMaster(CanPort& port, MasterConfig config) : port_(port), config_(config) {}

bool CanOpenMaster::send(const can::CanFrame& frame) {
  if (port_.send(frame) == SendResult::kSent) return true;
  ++counters_.tx_failures;
  return false;
}

NodeHealth& CanOpenMaster::health_of(std::uint8_t node) {
  if (can::is_drive_node(node)) return health_[static_cast<std::size_t>(can::joint_of_node(node))];
  if (node == can::kTrackerNode) return health_[kJoints];
  return no_node_;
}

const NodeHealth& CanOpenMaster::node_health(std::uint8_t node) const {
  return const_cast<CanOpenMaster*>(this)->health_of(node);
}

double CanOpenMaster::heartbeat_age_s(std::uint8_t node) const {
  const NodeHealth& h = node_health(node);
  return h.heard ? now_s_ - h.last_heartbeat_s : std::numeric_limits<double>::infinity();
}

bool CanOpenMaster::node_lost(std::uint8_t node) const {
  const double period_ms =
      node == can::kTrackerNode ? config_.tracker_heartbeat_ms : config_.drive_heartbeat_ms;
  return heartbeat_age_s(node) > config_.heartbeat_timeout_factor * period_ms * 1e-3;
}

void CanOpenMaster::send_nmt(can::cia301::NmtCommand command, std::uint8_t node) {
  can::CanFrame f;
  if (can::encode(can::NmtMessage{command, node}, f) == CodecStatus::kOk) send(f);
}

// ---- received frames ------------------------------------------------------------------------

void CanOpenMaster::handle(const ReceivedFrame& rx) {
  const can::FrameAddress address = can::classify(rx.frame.id);
  switch (address.kind) {
    case MessageKind::kHeartbeat:
      handle_heartbeat(rx.frame);
      return;
    case MessageKind::kEmergency:
      handle_emergency(rx.frame);
      return;
    case MessageKind::kSdoResponse:
      handle_sdo_response(rx.frame);
      return;
    case MessageKind::kDriveMotionFeedback:
    case MessageKind::kDriveStatusFeedback:
      handle_feedback(rx, address.kind);
      return;
    case MessageKind::kTrackerHeader:
    case MessageKind::kTrackerPositionXy:
    case MessageKind::kTrackerPositionZQw:
    case MessageKind::kTrackerQuaternionXyz:
      handle_tracker_frame(rx.frame);
      return;
    case MessageKind::kUnknown:
      counters_.rejects.count(CodecStatus::kUnknownId);
      return;
    default:  // NMT, SYNC, RPDO, SDO requests: the master's own identifiers, from another sender
      ++counters_.unexpected;
      ++counters_.foreign_commands;
      return;
  }
}

void CanOpenMaster::handle_heartbeat(const can::CanFrame& frame) {
  can::HeartbeatMessage m;
  if (!decoded_or_rejected(frame, m, counters_)) return;
  if (m.node == can::kMasterNode) {  // a second master
    ++counters_.unexpected;
    ++counters_.foreign_commands;
    return;
  }
  NodeHealth& h = health_of(m.node);
  if (m.state == NmtState::kBootUp && h.heard && h.state != NmtState::kBootUp) ++h.unexpected_boots;
  h.heard = true;
  h.state = m.state;
  h.last_heartbeat_s = now_s_;
}

void CanOpenMaster::handle_emergency(const can::CanFrame& frame) {
  can::EmergencyMessage m;
  if (!decoded_or_rejected(frame, m, counters_)) return;
  NodeHealth& h = health_of(m.node);
  h.last_emcy_code = m.error_code;
  h.last_error_register = m.error_register;
  // "No error" (error reset) is no emergency: counted apart.
  if (m.error_code == can::cia301::emcy::kNoError)
    ++h.emcy_reset_count;
  else
    ++h.emcy_count;
}

void CanOpenMaster::handle_sdo_response(const can::CanFrame& frame) {
  can::SdoResponse m;
  if (!decoded_or_rejected(frame, m, counters_)) return;
  if (pending_sdo_ && m.node == pending_sdo_->node && m.index == pending_sdo_->index &&
      m.subindex == pending_sdo_->subindex) {
    sdo_answer_ = m;
  } else {
    ++counters_.unexpected;  // an answer to no open request
  }
}

void CanOpenMaster::handle_tracker_frame(const can::CanFrame& frame) {
  can::TrackerSample sample;
  if (!tracker_.on_frame(frame, sample)) return;
  if (tracker_size_ == kTrackerQueue) {  // keep the newest: drop the oldest
    tracker_head_ = (tracker_head_ + 1) % kTrackerQueue;
    --tracker_size_;
    ++counters_.tracker_overflow;
  }
  tracker_queue_[static_cast<std::size_t>((tracker_head_ + tracker_size_) % kTrackerQueue)] =
      sample;
  ++tracker_size_;
}

void CanOpenMaster::handle_feedback(const ReceivedFrame& rx, MessageKind kind) {
  std::uint8_t node = 0, counter = 0;
  can::DriveMotionFeedback motion;
  can::DriveStatusFeedback status;
  const CodecStatus s = kind == MessageKind::kDriveMotionFeedback ? can::decode(rx.frame, motion)
                                                                  : can::decode(rx.frame, status);
  if (s != CodecStatus::kOk) {
    counters_.rejects.count(s);
    return;
  }
  node = kind == MessageKind::kDriveMotionFeedback ? motion.node : status.node;
  counter = kind == MessageKind::kDriveMotionFeedback ? motion.sync_counter : status.sync_counter;
  DriveFeedback& fb = feedback_[static_cast<std::size_t>(can::joint_of_node(node))];
  const bool is_motion = kind == MessageKind::kDriveMotionFeedback;
  const bool already = is_motion ? fb.motion_fresh : fb.status_fresh;
  const can::CanFrame& taken = is_motion ? fb.motion_frame : fb.status_frame;
  const std::uint8_t taken_counter =
      is_motion ? fb.motion_counter : fb.status_counter;  // SYNC counters are 1..240
  if (taken_counter != 0 && counter == taken_counter &&
      rx.frame != taken) {  // two senders, one identifier
    ++counters_.rejects.conflicting;
    return;
  }
  if (counter != sync_counter_ || already) {  // an older SYNC's sample, or a duplicate
    ++counters_.rejects.stale;
    return;
  }
  if (is_motion) {
    fb.motion_frame = rx.frame;
    fb.motion_counter = counter;
  } else {
    fb.status_frame = rx.frame;
    fb.status_counter = counter;
  }
  if (kind == MessageKind::kDriveMotionFeedback) {
    fb.position_rad = motion.position_rad;
    fb.velocity_rad_s = motion.velocity_rad_s;
    fb.motion_fresh = true;
  } else {
    fb.statusword = status.statusword;
    fb.state = can::cia402::decode_statusword(status.statusword);
    fb.torque_Nm = status.torque_Nm;
    fb.mode_display = status.mode_display;
    fb.error_register = status.error_register;
    fb.status_fresh = true;
  }
  fb.receive_time_ns = rx.timestamp_ns;
}

void CanOpenMaster::pump(std::int64_t timeout_us) {
  const double deadline = wall_s() + timeout_us * 1e-6;
  for (;;) {
    ReceivedFrame rx;
    while (port_.receive(rx)) handle(rx);
    const std::int64_t left = remaining_us(deadline);
    if (left <= 0) return;
    port_.wait_readable(left);
  }
}

// ---- SDO -------------------------------------------------------------------------------------

bool CanOpenMaster::transfer(const can::SdoRequest& request, can::SdoResponse& response) {
  can::CanFrame f;
  if (can::encode(request, f) != CodecStatus::kOk) return false;
  for (int attempt = 0; attempt < config_.sdo_attempts; ++attempt) {
    pending_sdo_ = request;
    sdo_answer_.reset();
    if (!send(f)) continue;
    const double deadline = wall_s() + config_.sdo_timeout_s;
    while (!sdo_answer_) {
      const std::int64_t left = remaining_us(deadline);
      if (left <= 0) break;
      if (!port_.wait_readable(left)) continue;
      ReceivedFrame rx;
      while (!sdo_answer_ && port_.receive(rx)) handle(rx);
    }
    if (sdo_answer_) {
      response = *sdo_answer_;
      pending_sdo_.reset();
      sdo_answer_.reset();
      if (response.kind == can::SdoResponse::Kind::kAbort) ++counters_.sdo_aborts;
      return true;
    }
    ++counters_.sdo_timeouts;
  }
  pending_sdo_.reset();
  return false;
}

bool CanOpenMaster::sdo_write(std::uint8_t node, const SdoWrite& write, std::uint32_t* abort_code) {
  can::SdoRequest request{
      node, can::SdoRequest::Kind::kDownload, write.index, write.subindex, write.size, write.value};
  can::SdoResponse response;
  if (!transfer(request, response)) return false;
  if (response.kind == can::SdoResponse::Kind::kAbort) {
    if (abort_code) *abort_code = response.value;
    return false;
  }
  return response.kind == can::SdoResponse::Kind::kDownloadAck;
}

bool CanOpenMaster::sdo_read(std::uint8_t node, std::uint16_t index, std::uint8_t subindex,
                             std::uint32_t& value, std::uint32_t* abort_code) {
  can::SdoRequest request{node, can::SdoRequest::Kind::kUpload, index, subindex, 0, 0};
  can::SdoResponse response;
  if (!transfer(request, response)) return false;
  if (response.kind == can::SdoResponse::Kind::kAbort) {
    if (abort_code) *abort_code = response.value;
    return false;
  }
  if (response.kind != can::SdoResponse::Kind::kUploadData) return false;
  value = response.value;
  return true;
}

// ---- start-up ----------------------------------------------------------------------------------

bool CanOpenMaster::reset_communication_and_wait_boot(double timeout_s) {
  for (NodeHealth& h : health_) h = NodeHealth{};
  send_nmt(can::cia301::NmtCommand::kResetCommunication, 0);
  const double deadline = wall_s() + timeout_s;
  auto all_booted = [&] {
    for (const NodeHealth& h : health_)
      if (!h.heard) return false;
    return true;
  };
  while (!all_booted()) {
    const std::int64_t left = remaining_us(deadline);
    if (left <= 0) return false;
    if (!port_.wait_readable(left)) continue;
    ReceivedFrame rx;
    while (port_.receive(rx)) handle(rx);
  }
  return true;
}

// A drive refuses an identity whose CRC seed is the one it holds (its previous master's): then
// every drive gets a newly drawn one. 4 draws: a refusal has probability 1/256 per drive.
bool CanOpenMaster::write_session_identity() {
  constexpr int kDraws = 4;
  std::random_device entropy;
  for (int draw = 0; draw < kDraws; ++draw) {
    std::uint32_t identity = 0;
    while (identity == 0) identity = static_cast<std::uint32_t>(entropy());
    bool refused = false;
    for (int j = 0; j < kJoints && !refused; ++j) {
      std::uint32_t abort = 0;
      if (sdo_write(can::node_of_joint(j),
                    {can::cia402::od::kMasterSessionIdentity, 0, 4, identity}, &abort))
        continue;
      if (abort != can::cia301::sdo::kAbortValueRange) return false;
      refused = true;
    }
    if (!refused) {
      session_identity_ = identity;
      return true;
    }
  }
  return false;
}

bool CanOpenMaster::configure_nodes() {
  session_identity_ = 0;
  if (!write_session_identity()) return false;
  for (int j = 0; j < kJoints; ++j) {
    const std::uint8_t node = can::node_of_joint(j);
    std::uint32_t device_type = 0;
    if (!sdo_read(node, can::cia301::od::kDeviceType, 0, device_type) ||
        device_type != can::cia402::kDeviceTypeServoDrive) {
      return false;  // not a CiA 402 servo drive at this node-ID
    }
    DriveConfigurationParameters p;
    p.mode = config_.mode;
    p.heartbeat_producer_ms = config_.drive_heartbeat_ms;
    p.master_heartbeat_timeout_ms = static_cast<std::uint16_t>(
        std::lround(config_.heartbeat_timeout_factor * config_.master_heartbeat_ms));
    p.master_node = can::kMasterNode;
    p.max_torque_Nm = config_.max_torque_Nm[static_cast<std::size_t>(j)];
    for (const SdoWrite& w : drive_configuration(node, p)) {
      if (!sdo_write(node, w)) return false;
    }
    std::uint32_t mode = 0;
    if (!sdo_read(node, can::cia402::od::kModesOfOperationDisplay, 0, mode) ||
        static_cast<std::int8_t>(mode) != static_cast<std::int8_t>(config_.mode)) {
      return false;
    }
  }
  for (const SdoWrite& w : tracker_configuration(config_.tracker_heartbeat_ms)) {
    if (!sdo_write(can::kTrackerNode, w)) return false;
  }
  return true;
}

// ---- cycle -------------------------------------------------------------------------------------

void CanOpenMaster::begin_cycle(double now_s) {
  now_s_ = now_s;
  if (now_s_ + 1e-9 >= next_master_heartbeat_s_) {
    can::CanFrame hb;
    if (can::encode(can::HeartbeatMessage{can::kMasterNode, NmtState::kOperational}, hb) ==
        CodecStatus::kOk)
      send(hb);
    next_master_heartbeat_s_ = now_s_ + config_.master_heartbeat_ms * 1e-3;
  }
  sync_counter_ = can::cia301::next_sync_counter(sync_counter_);
  for (DriveFeedback& fb : feedback_) fb.motion_fresh = fb.status_fresh = false;
  can::CanFrame sync;
  if (can::encode(can::SyncMessage{sync_counter_}, sync) == CodecStatus::kOk) send(sync);
  ++counters_.cycles;
}

bool CanOpenMaster::await_feedback(std::int64_t timeout_us) {
  const double deadline = wall_s() + timeout_us * 1e-6;
  auto complete = [&] {
    for (const DriveFeedback& fb : feedback_)
      if (!fb.motion_fresh || !fb.status_fresh) return false;
    return true;
  };
  for (;;) {
    ReceivedFrame rx;
    while (port_.receive(rx)) handle(rx);
    if (complete()) return true;
    const std::int64_t left = remaining_us(deadline);
    if (left <= 0) break;
    port_.wait_readable(left);
  }
  for (const DriveFeedback& fb : feedback_)
    counters_.missing_feedback += (fb.motion_fresh ? 0 : 1) + (fb.status_fresh ? 0 : 1);
  return false;
}

bool CanOpenMaster::all_drives_in(DriveState state) const {
  for (const DriveFeedback& fb : feedback_)
    if (!fb.status_fresh || fb.state != state) return false;
  return true;
}

bool CanOpenMaster::send_commands(const JointCommand& command) {
  if (sync_counter_ == 0) return false;
  const bool torque_mode = config_.mode == can::cia402::ModeOfOperation::kCyclicSynchronousTorque;
  // A value a drive must not get (non-finite, beyond its limit) is never sent, but every drive
  // still gets its RPDO: all of them "quick stop" from now on (the drives brake themselves and
  // stay there until request_enable() again), so the arm stops as one and the drives' command
  // watchdogs keep seeing a live master.
  bool values_ok = true;
  for (int j = 0; j < kJoints; ++j) {
    const auto i = static_cast<std::size_t>(j);
    const double value = torque_mode ? command.torque_Nm[i] : command.position_rad[i];
    if (!std::isfinite(value) || (torque_mode && !(std::fabs(value) <= config_.max_torque_Nm[i])))
      values_ok = false;
  }
  if (!values_ok) target_ = DriveState::kQuickStopActive;
  std::array<can::CanFrame, kJoints> frames;
  for (int j = 0; j < kJoints; ++j) {
    const auto i = static_cast<std::size_t>(j);
    DriveFeedback& fb = feedback_[i];
    fb.status_missing_cycles = fb.status_fresh ? 0 : fb.status_missing_cycles + 1;
    const bool state_known =
        fb.status_fresh ||
        (fb.status_counter != 0 && fb.status_missing_cycles <= kMaxStatusMissingCycles);
    const DriveState state = state_known ? fb.state : DriveState::kUnknown;
    const bool resetting = fault_reset_cycles_ > 0 && fault_reset_phase_;
    const std::uint16_t controlword =
        values_ok ? can::cia402::controlword_toward(state, target_, resetting)
                  : can::cia402::cw::kCmdQuickStop;
    const bool enabled = values_ok && state == DriveState::kOperationEnabled &&
                         target_ == DriveState::kOperationEnabled;
    const std::uint8_t node = can::node_of_joint(j);
    CodecStatus s;
    if (torque_mode) {
      const double torque = enabled ? command.torque_Nm[i] : 0.0;
      s = can::encode(can::DriveTorqueCommand{node, controlword, torque, sync_counter_}, frames[i],
                      session_identity_);
    } else {
      const double position = enabled ? command.position_rad[i] : fb.position_rad;
      s = can::encode(can::DrivePositionCommand{node, controlword, position, sync_counter_},
                      frames[i], session_identity_);
    }
    if (s != CodecStatus::kOk) {  // beyond the protocol's range: quick stop, zero torque
      values_ok = false;
      target_ = DriveState::kQuickStopActive;
      s = torque_mode ? can::encode(can::DriveTorqueCommand{node, can::cia402::cw::kCmdQuickStop,
                                                            0.0, sync_counter_},
                                    frames[i], session_identity_)
                      : can::encode(can::DrivePositionCommand{node, can::cia402::cw::kCmdQuickStop,
                                                              fb.position_rad, sync_counter_},
                                    frames[i], session_identity_);
      if (s != CodecStatus::kOk) return false;
    }
  }
  fault_reset_phase_ = !fault_reset_phase_;
  if (fault_reset_cycles_ > 0) --fault_reset_cycles_;
  bool all_sent = true;
  for (const can::CanFrame& f : frames) all_sent = send(f) && all_sent;
  return all_sent && values_ok;
}

bool CanOpenMaster::pop_tracker_sample(can::TrackerSample& sample) {
  if (tracker_size_ == 0) return false;
  sample = tracker_queue_[static_cast<std::size_t>(tracker_head_)];
  tracker_head_ = (tracker_head_ + 1) % kTrackerQueue;
  --tracker_size_;
  return true;
}

}  // namespace needle::hal
