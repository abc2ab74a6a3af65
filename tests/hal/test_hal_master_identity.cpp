// Command integrity (hal/dbc/PROTOCOL.md, "Master identity"): the master's session identity is
// written to every drive at start-up and keys the commands' CRC; a command computed without it is
// refused, the second within 8 periods faults the drive (torque off, brake, EMCY); a restarted
// master has a new identity and its predecessor's commands are refused; SYNC and NMT from a
// second sender are made harmless or stop the drives safely.
#include <gtest/gtest.h>

#include "firmware/can/bus_layout.hpp"
#include "firmware/can/e2e.hpp"
#include "hal/robot/robot_interface.hpp"
#include "tests/hal/robot_rig.hpp"

namespace needle::hal {
namespace {

using can::cia402::DriveState;
namespace od402 = can::cia402::od;
namespace sdo = can::cia301::sdo;

constexpr int kJoint = 2;  // drive A3, node 3

// The rig with a second sender on the bus.
struct Rig : test::RobotRig {
  CanPort& intruder = bus.open_port();

  // One period; `rogue` (if given) goes on the bus after the master's commands.
  void cycle(const can::CanFrame* rogue = nullptr) {
    robot.read(now_s, state);
    robot.write(command);
    if (rogue) {
      robot.master().pump(5000);
      intruder.send(*rogue);
    }
    robot.master().pump(5000);
    now_s += 0.005;
  }
  // A well-formed RPDO1 for this SYNC (enable operation, +5 Nm) keyed by `identity`.
  can::CanFrame rpdo(std::uint32_t identity) {
    can::CanFrame f;
    EXPECT_EQ(can::encode(can::DriveTorqueCommand{can::node_of_joint(kJoint),
                                                  can::cia402::cw::kCmdEnableOperation, 5.0,
                                                  robot.master().sync_counter()},
                          f, identity),
              can::CodecStatus::kOk);
    return f;
  }
};

TEST(HalMasterIdentity, CommandWithoutTheIdentityIsRefusedAndTheSecondFaultsTheDrive) {
  Rig rig;
  rig.enable();
  const std::uint32_t identity = rig.robot.master().session_identity();
  ASSERT_NE(identity, 0u);
  can::CanFrame rogue = rig.rpdo(0);  // right layout, range and counter; CRC without the identity
  rig.cycle(&rogue);
  for (int k = 0; k < 10; ++k)
    rig.cycle();  // one alone is tolerated (a corruption the CAN CRC missed)
  EXPECT_EQ(rig.state.drive_state[kJoint], DriveState::kOperationEnabled);
  for (int k = 0; k < 2; ++k) {
    rogue = rig.rpdo(0);
    rig.cycle(&rogue);
  }
  rig.cycle();
  EXPECT_EQ(rig.state.drive_state[kJoint], DriveState::kFault);
  EXPECT_EQ(rig.robot.health().last_emcy_code[kJoint], can::cia301::emcy::kProtocolError);
  EXPECT_EQ(rig.robot.health().master.foreign_commands, 3u) << "the master saw every rogue frame";
  rig.nodes.stop();
  const sim::DriveNode& drive = rig.nodes.host().drive(kJoint);
  for (int j = 0; j < kJoints; ++j)
    EXPECT_EQ(rig.nodes.host().drive(j).session_identity(), identity);
  EXPECT_EQ(drive.unauthenticated_commands(), 3u);
  EXPECT_EQ(drive.counters().rejects.of(can::CodecStatus::kBadCrc), 3u);
  EXPECT_TRUE(drive.brake_engaged());
  EXPECT_EQ(drive.applied_torque_Nm(), 0.0);
  EXPECT_EQ(rig.nodes.host().drive(0).unauthenticated_commands(), 0u)
      << "the master's own commands pass";
}

TEST(HalMasterIdentity, RestartedMasterHasANewIdentityAndItsPredecessorsCommandsAreRefused) {
  Rig rig;
  rig.enable();
  const std::uint32_t first = rig.robot.master().session_identity();
  // The controller restarts: a new master on the bus, the old one silent (or stale).
  RobotInterface restarted(rig.bus.open_port(), Rig::config());
  ASSERT_EQ(restarted.start_up(), HardwareReturn::kOk);
  restarted.request_enable(true);
  ASSERT_EQ(restarted.run_until_drives(DriveState::kOperationEnabled, rig.now_s),
            HardwareReturn::kOk)
      << "the drives take the new master's commands";
  const std::uint32_t second = restarted.master().session_identity();
  EXPECT_NE(second, 0u);
  EXPECT_NE(can::e2e::identity_seed(second), can::e2e::identity_seed(first))
      << "told apart on every frame";
  // The old master's command for this SYNC, keyed with its identity.
  JointState state;
  restarted.read(rig.now_s, state);
  can::CanFrame stale;
  ASSERT_EQ(can::encode(can::DriveTorqueCommand{can::node_of_joint(kJoint),
                                                can::cia402::cw::kCmdEnableOperation, 5.0,
                                                state.sync_counter},
                        stale, first),
            can::CodecStatus::kOk);
  rig.intruder.send(stale);
  restarted.write(JointCommand{});
  restarted.master().pump(20000);
  rig.nodes.stop();
  for (int j = 0; j < kJoints; ++j) EXPECT_EQ(rig.nodes.host().drive(j).session_identity(), second);
  EXPECT_EQ(rig.nodes.host().drive(kJoint).unauthenticated_commands(), 1u);
  EXPECT_NE(rig.nodes.host().drive(kJoint).applied_torque_Nm(), 5.0);
}

TEST(HalMasterIdentity, IdentityObjectIsWriteOnlyNeverZeroPreOperationalOnlyAndNewInSeed) {
  Rig rig;
  rig.enable();
  CanOpenMaster& m = rig.robot.master();
  const std::uint8_t node = can::node_of_joint(kJoint);
  const std::uint32_t identity = m.session_identity();
  std::uint32_t value = 0, abort = 0;
  EXPECT_FALSE(m.sdo_read(node, od402::kMasterSessionIdentity, 0, value, &abort));
  EXPECT_EQ(abort, sdo::kAbortWriteOnly);
  EXPECT_FALSE(m.sdo_write(node, {od402::kMasterSessionIdentity, 0, 4, identity ^ 0x100u}, &abort));
  EXPECT_EQ(abort, sdo::kAbortDeviceState) << "not in operational";
  ASSERT_EQ(rig.robot.shut_down(rig.now_s), HardwareReturn::kOk);  // disabled, pre-operational
  EXPECT_FALSE(m.sdo_write(node, {od402::kMasterSessionIdentity, 0, 4, 0u}, &abort));
  EXPECT_EQ(abort, sdo::kAbortValueRange);
  std::uint32_t same_seed = 1;
  while (same_seed == identity ||
         can::e2e::identity_seed(same_seed) != can::e2e::identity_seed(identity))
    ++same_seed;
  EXPECT_FALSE(m.sdo_write(node, {od402::kMasterSessionIdentity, 0, 4, same_seed}, &abort));
  EXPECT_EQ(abort, sdo::kAbortValueRange);
  std::uint32_t other_seed = same_seed + 1;
  while (can::e2e::identity_seed(other_seed) == can::e2e::identity_seed(identity)) ++other_seed;
  EXPECT_TRUE(m.sdo_write(node, {od402::kMasterSessionIdentity, 0, 4, other_seed}));
  rig.nodes.stop();
  EXPECT_EQ(rig.nodes.host().drive(kJoint).session_identity(), other_seed);
}

TEST(HalMasterIdentity, ForeignNmtLeavingOperationalBrakesEveryPoweredDrive) {
  Rig rig;
  rig.enable();
  rig.cycle();
  can::CanFrame nmt;
  ASSERT_EQ(can::encode(can::NmtMessage{can::cia301::NmtCommand::kEnterPreOperational, 0}, nmt),
            can::CodecStatus::kOk);
  rig.intruder.send(nmt);
  rig.robot.master().pump(20000);
  EXPECT_EQ(rig.robot.health().master.foreign_commands, 1u);
  EXPECT_EQ(rig.robot.health().last_emcy_code[kJoint], can::cia301::emcy::kProtocolError);
  rig.nodes.stop();
  for (int j = 0; j < kJoints; ++j) {
    const sim::DriveNode& d = rig.nodes.host().drive(j);
    EXPECT_FALSE(d.state_machine().follows_command()) << "A" << j + 1;
    EXPECT_TRUE(d.brake_engaged()) << "A" << j + 1 << " kept its torque without PDOs";
    EXPECT_EQ(d.applied_torque_Nm(), 0.0);
  }
}

TEST(HalMasterIdentity, RepeatedSyncIsNotActedOnTwiceAndOneBehindFaultsTheDrives) {
  Rig rig;
  rig.enable();
  rig.cycle();
  const std::uint64_t stale_before = rig.robot.health().master.rejects.stale;
  can::CanFrame sync;
  ASSERT_EQ(can::encode(can::SyncMessage{rig.robot.master().sync_counter()}, sync),
            can::CodecStatus::kOk);
  rig.intruder.send(sync);  // a repeat of the current SYNC
  rig.robot.master().pump(20000);
  EXPECT_EQ(rig.robot.health().master.rejects.stale, stale_before) << "no second set of feedback";
  for (int k = 0; k < 3; ++k) rig.cycle();
  EXPECT_EQ(rig.state.drive_state[kJoint], DriveState::kOperationEnabled);
  const std::uint8_t behind =
      rig.robot.master().sync_counter() == 1 ? 240 : rig.robot.master().sync_counter() - 1;
  ASSERT_EQ(can::encode(can::SyncMessage{behind}, sync), can::CodecStatus::kOk);
  rig.intruder.send(sync);
  rig.robot.master().pump(20000);
  rig.cycle();
  EXPECT_EQ(rig.state.drive_state[kJoint], DriveState::kFault);
  rig.nodes.stop();
  for (int j = 0; j < kJoints; ++j) {
    const sim::DriveNode& d = rig.nodes.host().drive(j);
    EXPECT_EQ(d.counters().rejects.stale, 1u) << "A" << j + 1;
    EXPECT_EQ(d.counters().rejects.conflicting, 1u) << "A" << j + 1;
    EXPECT_TRUE(d.brake_engaged()) << "A" << j + 1;
  }
}

}  // namespace
}  // namespace needle::hal
