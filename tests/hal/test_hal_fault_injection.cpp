// Fault injection on the in-process bus (lockstep, master + simulated nodes): corrupted, lost,
// duplicated, stale, wrong-length and unknown frames are counted and refused by whoever receives
// them and never change a state; a drive without commands faults and says so by EMCY; a lost
// master heartbeat faults the drives; fault reset and bus-off recovery bring the arm back.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>

#include "firmware/can/bus_layout.hpp"
#include "firmware/can/e2e.hpp"
#include "hal/robot/robot_interface.hpp"
#include "tests/hal/robot_rig.hpp"

namespace needle::hal {
namespace {

using can::cia402::DriveState;

// One period: read the feedback of this SYNC, write the commands.
struct Rig : test::RobotRig {
  HardwareReturn cycle() {
    const HardwareReturn r = robot.read(now_s, state);
    robot.write(command);
    now_s += 0.005;
    return r;
  }
};

TEST(HalFaultInjection, CorruptedFeedbackIsRefusedAndCounted) {
  Rig rig;
  rig.enable();
  std::atomic<int> corrupt{0};
  rig.bus.set_hook([&](can::CanFrame& f) {
    if (f.id == can::drive_motion_feedback_id(3) && corrupt.fetch_sub(1) > 0) f.data[0] ^= 0x01;
    return InProcessBus::HookAction::kDeliver;
  });
  corrupt = 1;
  const double q_before = rig.state.position_rad[2];
  EXPECT_EQ(rig.cycle(), HardwareReturn::kError) << "joint 3's state of this SYNC is missing";
  EXPECT_FALSE(rig.state.complete);
  EXPECT_EQ(rig.state.position_rad[2], q_before) << "the corrupted value was not taken";
  EXPECT_EQ(rig.robot.health().master.rejects.of(can::CodecStatus::kBadCrc), 1u);
  EXPECT_EQ(rig.robot.health().master.missing_feedback, 1u);
  EXPECT_EQ(rig.cycle(), HardwareReturn::kOk) << "next cycle is clean again";
}

TEST(HalFaultInjection, DuplicatedAndStaleFeedbackRefused) {
  Rig rig;
  rig.enable();
  std::atomic<bool> duplicate{true};
  rig.bus.set_hook([&](can::CanFrame& f) {
    if (f.id == can::drive_status_feedback_id(5) && duplicate.exchange(false))
      return InProcessBus::HookAction::kDuplicate;
    return InProcessBus::HookAction::kDeliver;
  });
  EXPECT_EQ(rig.cycle(), HardwareReturn::kOk);
  EXPECT_EQ(rig.cycle(), HardwareReturn::kOk);
  EXPECT_EQ(rig.robot.health().master.rejects.stale, 1u);
  // A replayed feedback frame of an old SYNC (valid CRC, old counter) is stale.
  can::CanFrame old;
  ASSERT_EQ(can::encode(can::DriveMotionFeedback{2, 0.5, 0.0, 1}, old), can::CodecStatus::kOk);
  CanPort& intruder = rig.bus.open_port();
  intruder.send(old);
  EXPECT_EQ(rig.cycle(), HardwareReturn::kOk);
  EXPECT_EQ(rig.robot.health().master.rejects.stale, 2u);
  EXPECT_EQ(rig.robot.health().master.rejects.conflicting, 0u)
      << "a duplicate or an old frame is no second sender";
  EXPECT_NE(rig.state.position_rad[1], 0.5);
}

TEST(HalFaultInjection, RogueFeedbackWithTheCurrentCounterIsConflicting) {
  // A rogue node sends a well-formed TPDO1 on drive 4's identifier with the counter the master
  // just took from the real drive (valid CRC), other content: a second sender (spoofing).
  Rig rig;
  rig.enable();
  EXPECT_EQ(rig.cycle(), HardwareReturn::kOk);
  const std::uint8_t taken = rig.state.sync_counter;
  const double q4 = rig.state.position_rad[3];
  can::CanFrame rogue;
  ASSERT_EQ(can::encode(can::DriveMotionFeedback{4, q4 + 0.01, 0.0, taken}, rogue),
            can::CodecStatus::kOk);
  CanPort& intruder = rig.bus.open_port();
  intruder.send(rogue);
  EXPECT_EQ(rig.cycle(), HardwareReturn::kOk);
  EXPECT_EQ(rig.robot.health().master.rejects.conflicting, 1u);
  EXPECT_EQ(rig.robot.health().master.rejects.stale, 0u) << "counted twice";
  EXPECT_NE(rig.state.position_rad[3], q4 + 0.01) << "the rogue value was taken";
  // Benign duplicates never count as conflicting (bit-identical):
  // DuplicatedAndStaleFeedbackRefused.
}

TEST(HalFaultInjection, OneLostStatusFrameDoesNotDisableTheDrive) {
  // Drive 5's TPDO2 lost for n SYNCs in a row: up to kMaxStatusMissingCycles the master keeps
  // walking it by its last validated state (enable operation); beyond, the state is unknown and
  // the drive is sent "disable voltage".
  // (With no grace, the old behaviour, one lost frame shows as Switch on disabled here.)
  for (const std::uint32_t lost : {1u, kMaxStatusMissingCycles, kMaxStatusMissingCycles + 1}) {
    Rig rig;
    rig.enable();
    std::atomic<int> drop{static_cast<int>(lost)};
    rig.bus.set_hook([&](can::CanFrame& f) {
      if (f.id == can::drive_status_feedback_id(5) && drop.fetch_sub(1) > 0)
        return InProcessBus::HookAction::kDrop;
      return InProcessBus::HookAction::kDeliver;
    });
    for (std::uint32_t k = 0; k < lost; ++k) EXPECT_EQ(rig.cycle(), HardwareReturn::kError);
    rig.bus.set_hook(nullptr);
    // A disable-voltage answer to SYNC k shows in the status of SYNC k+1: watch 4 cycles.
    bool enabled = true;
    for (int k = 0; k < 4; ++k) {
      EXPECT_EQ(rig.cycle(), HardwareReturn::kOk);
      enabled = enabled && rig.state.drive_state[4] == DriveState::kOperationEnabled;
    }
    if (lost <= kMaxStatusMissingCycles) {
      EXPECT_TRUE(enabled) << lost << " lost status frames disabled the drive";
    } else {
      EXPECT_FALSE(enabled) << "an unknown drive kept being enabled";
    }
  }
}

TEST(HalFaultInjection, MalformedAndUnknownFramesAtTheMaster) {
  Rig rig;
  rig.enable();
  CanPort& intruder = rig.bus.open_port();
  can::CanFrame short_fb;
  ASSERT_EQ(can::encode(can::DriveMotionFeedback{4, 0.1, 0.0, 1}, short_fb), can::CodecStatus::kOk);
  short_fb.length = 7;
  intruder.send(short_fb);
  can::CanFrame unknown;
  unknown.id = 0x123;
  unknown.length = 2;
  intruder.send(unknown);
  // SYNC from someone else: a second master on the bus. It repeats the current counter, which
  // the drives do not act on twice (one behind it faults them: test_hal_master_identity.cpp).
  can::CanFrame foreign_sync;
  ASSERT_EQ(can::encode(can::SyncMessage{rig.robot.master().sync_counter()}, foreign_sync),
            can::CodecStatus::kOk);
  intruder.send(foreign_sync);
  EXPECT_EQ(rig.cycle(), HardwareReturn::kOk);
  const RobotHealth h = rig.robot.health();
  EXPECT_EQ(h.master.rejects.of(can::CodecStatus::kWrongLength), 1u);
  EXPECT_EQ(h.master.rejects.of(can::CodecStatus::kUnknownId), 1u);
  EXPECT_EQ(h.master.unexpected, 1u);
  EXPECT_EQ(h.master.foreign_commands, 1u) << "a SYNC the master did not send";
}

// A second sender on a drive's command identifier: after the master's RPDO of this SYNC, one
// with the same (valid) counter and CRC but another torque. The drive cannot tell which is the
// master's, so it trusts neither: fault, torque off, EMCY. The master sees the foreign RPDO on
// its own identifier.
TEST(HalFaultInjection, SecondCommandSenderFaultsTheDriveAndTheMasterSeesIt) {
  Rig rig;
  rig.enable();
  CanPort& intruder = rig.bus.open_port();
  rig.robot.read(rig.now_s, rig.state);
  rig.robot.write(rig.command);  // the master's RPDO for this SYNC (0 Nm)
  rig.robot.master().pump(20000);
  can::CanFrame rogue;
  // A rogue that knows the session identity (or whose CRC seed matches it, 1 in 256): the
  // second-command rule still catches it.
  ASSERT_EQ(can::encode(can::DriveTorqueCommand{3, 0x000F, 5.0, rig.state.sync_counter}, rogue,
                        rig.robot.master().session_identity()),
            can::CodecStatus::kOk);
  intruder.send(rogue);
  rig.robot.master().pump(20000);
  rig.now_s += 0.005;
  for (int k = 0; k < 3; ++k) rig.cycle();
  EXPECT_EQ(rig.state.drive_state[2], DriveState::kFault);
  EXPECT_EQ(rig.robot.health().last_emcy_code[2], can::cia301::emcy::kProtocolError);
  EXPECT_EQ(rig.robot.health().master.foreign_commands, 1u);
  rig.nodes.stop();
  EXPECT_EQ(rig.nodes.host().drive(2).counters().rejects.conflicting, 1u);
  EXPECT_NE(rig.nodes.host().drive(2).applied_torque_Nm(), 5.0) << "the rogue's torque never acted";
}

TEST(HalFaultInjection, DriveRefusesBadCommandsAndCountsGaps) {
  Rig rig;
  rig.enable();
  std::atomic<int> mode{0};
  rig.bus.set_hook([&](can::CanFrame& f) {
    if (f.id != can::drive_torque_command_id(2)) return InProcessBus::HookAction::kDeliver;
    switch (mode.exchange(0)) {
      case 1:
        f.data[2] ^= 0x40;
        return InProcessBus::HookAction::kDeliver;  // torque bits flipped
      case 2:
        return InProcessBus::HookAction::kDrop;
      case 3:
        return InProcessBus::HookAction::kDuplicate;
      case 4:
        f.length = 5;
        return InProcessBus::HookAction::kDeliver;
      default:
        return InProcessBus::HookAction::kDeliver;
    }
  });
  for (int m = 1; m <= 4; ++m) {
    mode = m;
    rig.cycle();
    rig.cycle();
  }
  rig.cycle();
  rig.nodes.stop();
  const sim::NodeCounters& c = rig.nodes.host().drive(1).counters();
  EXPECT_EQ(c.rejects.of(can::CodecStatus::kBadCrc), 1u);
  EXPECT_EQ(c.rejects.of(can::CodecStatus::kWrongLength), 1u);
  EXPECT_EQ(c.rejects.stale, 1u) << "the duplicate";
  EXPECT_EQ(c.missed_commands, 3u)
      << "corrupt, dropped and short command: three periods without one";
  EXPECT_EQ(c.rejects.sequence_gaps, 3u);
  EXPECT_EQ(rig.nodes.host().drive(1).state_machine().state(), DriveState::kOperationEnabled)
      << "single misses stay below the fault threshold";
  EXPECT_EQ(rig.nodes.host().drive(0).counters().rejects.total(), 0u);
}

TEST(HalFaultInjection, OverLimitTorqueNeverActsAndSilentMasterFaultsTheDrive) {
  Rig rig;
  rig.enable();
  // A frame from an intruder with 45 Nm for A7 (limit 40 Nm): valid CRC and counter.
  CanPort& intruder = rig.bus.open_port();
  rig.robot.read(rig.now_s, rig.state);
  can::CanFrame over;
  ASSERT_EQ(can::encode(can::DriveTorqueCommand{7, 0x000F, 45.0, rig.state.sync_counter}, over,
                        rig.robot.master().session_identity()),
            can::CodecStatus::kOk);
  intruder.send(over);
  rig.robot.write(rig.command);
  rig.now_s += 0.005;
  // Now the master stops commanding drive 2: after kMaxMissedCommands it faults with EMCY.
  rig.bus.set_hook([](can::CanFrame& f) {
    return f.id == can::drive_torque_command_id(2) ? InProcessBus::HookAction::kDrop
                                                   : InProcessBus::HookAction::kDeliver;
  });
  for (int k = 0; k < 10; ++k) rig.cycle();
  EXPECT_EQ(rig.state.drive_state[1], DriveState::kFault);
  const RobotHealth h = rig.robot.health();
  EXPECT_EQ(h.last_emcy_code[1], can::cia301::emcy::kCommandTimeout);
  EXPECT_GE(h.emcy_count[1], 1u);
  EXPECT_FALSE(h.drives_enabled);
  // Fault reset through the controlword once commands flow again.
  rig.bus.set_hook(nullptr);
  for (int k = 0; k < 10; ++k) rig.cycle();
  EXPECT_EQ(rig.state.drive_state[1], DriveState::kFault) << "no automatic fault reset";
  const std::uint32_t emergencies = rig.robot.health().emcy_count[1];
  rig.robot.acknowledge_faults();
  ASSERT_EQ(rig.robot.run_until_drives(DriveState::kOperationEnabled, rig.now_s),
            HardwareReturn::kOk);
  EXPECT_EQ(rig.robot.health().last_emcy_code[1], can::cia301::emcy::kNoError)
      << "error reset EMCY";
  EXPECT_EQ(rig.robot.health().emcy_count[1], emergencies) << "a \"no error\" EMCY is no emergency";
  rig.nodes.stop();
  EXPECT_EQ(rig.nodes.host().drive(6).counters().rejects.of(can::CodecStatus::kOutOfRange) +
                rig.nodes.host().drive(6).counters().rejects.stale,
            1u);
  EXPECT_LE(std::fabs(rig.nodes.host().drive(6).applied_torque_Nm()), 1e-12)
      << "45 Nm never reached A7";
}

TEST(HalFaultInjection, LostMasterHeartbeatFaultsEveryEnabledDrive) {
  Rig rig;
  rig.enable();
  rig.bus.set_hook([](can::CanFrame& f) {
    return f.id == 0x700u + can::kMasterNode ? InProcessBus::HookAction::kDrop
                                             : InProcessBus::HookAction::kDeliver;
  });
  for (int k = 0; k < 60; ++k) rig.cycle();  // 300 ms > 150 ms consumer time
  for (int j = 0; j < kJoints; ++j) {
    EXPECT_EQ(rig.state.drive_state[static_cast<std::size_t>(j)], DriveState::kFault) << j;
    EXPECT_EQ(rig.robot.health().last_emcy_code[static_cast<std::size_t>(j)],
              can::cia301::emcy::kHeartbeatError);
  }
}

TEST(HalFaultInjection, SilentNodeIsReportedLost) {
  Rig rig;
  rig.enable();
  rig.bus.set_hook([](can::CanFrame& f) {
    return f.id == 0x700u + can::kTrackerNode ? InProcessBus::HookAction::kDrop
                                              : InProcessBus::HookAction::kDeliver;
  });
  for (int k = 0; k < 60; ++k) rig.cycle();
  const RobotHealth h = rig.robot.health();
  EXPECT_FALSE(h.all_nodes_alive);
  EXPECT_GT(h.heartbeat_age_s[kJoints], 0.15);
  EXPECT_LE(h.heartbeat_age_s[0], 0.05 + 1e-9);
}

TEST(HalFaultInjection, BusOffRecoveryReinitialisesTheNodes) {
  Rig rig;
  rig.enable();
  rig.bus.force_bus_off();
  EXPECT_EQ(rig.cycle(), HardwareReturn::kError);
  EXPECT_EQ(rig.robot.health().bus_state, BusState::kBusOff);
  rig.nodes.stop();
  ASSERT_TRUE(rig.nodes.port().restart());
  rig.nodes.start();
  ASSERT_EQ(rig.robot.recover_bus_off(), HardwareReturn::kOk);
  rig.robot.request_enable(true);
  ASSERT_EQ(rig.robot.run_until_drives(DriveState::kOperationEnabled, rig.now_s),
            HardwareReturn::kOk);
  EXPECT_EQ(rig.cycle(), HardwareReturn::kOk);
  EXPECT_EQ(rig.robot.health().port.restarts, 1u);
}

}  // namespace
}  // namespace needle::hal
