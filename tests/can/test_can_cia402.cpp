// CiA 402 device control: statusword coding (table of the profile, written out as numbers),
// controlword coding, every transition 0..15 of the drive-side machine, and the master helper
// that walks a drive to Operation enabled.
#include <gtest/gtest.h>

#include "firmware/can/cia402.hpp"
#include "firmware/can/cia402_drive.hpp"

namespace needle::can::cia402 {
namespace {

TEST(CanCia402, StatuswordCodingTable) {
  // CiA 402-2 "state coding": xxxx xxxx x0xx 0000 etc. Don't-care bits set to 1 here where the
  // pattern allows, to prove the masks ignore them.
  EXPECT_EQ(decode_statusword(0x0000), DriveState::kNotReadyToSwitchOn);
  EXPECT_EQ(decode_statusword(0xFFB0), DriveState::kNotReadyToSwitchOn);  // x0xx 0000
  EXPECT_EQ(decode_statusword(0x0040), DriveState::kSwitchOnDisabled);
  EXPECT_EQ(decode_statusword(0xFFF0), DriveState::kSwitchOnDisabled);  // x1xx 0000
  EXPECT_EQ(decode_statusword(0x0021), DriveState::kReadyToSwitchOn);
  EXPECT_EQ(decode_statusword(0xFF31), DriveState::kReadyToSwitchOn);  // x01x 0001
  EXPECT_EQ(decode_statusword(0x0023), DriveState::kSwitchedOn);
  EXPECT_EQ(decode_statusword(0x0027), DriveState::kOperationEnabled);
  EXPECT_EQ(decode_statusword(0x1637), DriveState::kOperationEnabled);  // typical OE word
  EXPECT_EQ(decode_statusword(0x0007), DriveState::kQuickStopActive);
  EXPECT_EQ(decode_statusword(0x000F), DriveState::kFaultReactionActive);
  EXPECT_EQ(decode_statusword(0x002F), DriveState::kFaultReactionActive);
  EXPECT_EQ(decode_statusword(0x0008), DriveState::kFault);
  EXPECT_EQ(decode_statusword(0x0238), DriveState::kFault);
  EXPECT_EQ(decode_statusword(0x0048), DriveState::kUnknown);  // fault + switch on disabled
  for (DriveState s :
       {DriveState::kNotReadyToSwitchOn, DriveState::kSwitchOnDisabled,
        DriveState::kReadyToSwitchOn, DriveState::kSwitchedOn, DriveState::kOperationEnabled,
        DriveState::kQuickStopActive, DriveState::kFaultReactionActive, DriveState::kFault}) {
    EXPECT_EQ(decode_statusword(statusword_bits(s)), s) << to_string(s);
  }
}

TEST(CanCia402, ControlwordCommandTable) {
  EXPECT_EQ(decode_controlword(0x0006), DeviceCommand::kShutdown);
  EXPECT_EQ(decode_controlword(0x000E), DeviceCommand::kShutdown);  // bit 3 is x
  EXPECT_EQ(decode_controlword(0x0007), DeviceCommand::kSwitchOn);
  EXPECT_EQ(decode_controlword(0x000F), DeviceCommand::kEnableOperation);
  EXPECT_EQ(decode_controlword(0x0000), DeviceCommand::kDisableVoltage);
  EXPECT_EQ(decode_controlword(0x000D), DeviceCommand::kDisableVoltage);  // x x 0 x
  EXPECT_EQ(decode_controlword(0x0002), DeviceCommand::kQuickStop);
  EXPECT_EQ(decode_controlword(0x000B), DeviceCommand::kQuickStop);
  EXPECT_EQ(decode_controlword(0x0080), DeviceCommand::kFaultReset);
  EXPECT_EQ(decode_controlword(0x008F), DeviceCommand::kFaultReset);
}

DriveStateMachine in_state(DriveState target) {
  DriveStateMachine m;
  m.power_on();
  const std::uint16_t path[] = {cw::kCmdShutdown, cw::kCmdSwitchOn, cw::kCmdEnableOperation};
  int i = 0;
  while (m.state() != target && i < 3) m.apply_controlword(path[i++]);
  return m;
}

TEST(CanCia402, DriveTransitionsZeroToFifteen) {
  DriveStateMachine m;
  EXPECT_EQ(m.state(), DriveState::kNotReadyToSwitchOn);
  m.power_on();  // 0, 1
  EXPECT_EQ(m.state(), DriveState::kSwitchOnDisabled);
  EXPECT_TRUE(m.brake_applied());
  EXPECT_TRUE(m.apply_controlword(cw::kCmdShutdown));  // 2
  EXPECT_EQ(m.state(), DriveState::kReadyToSwitchOn);
  EXPECT_TRUE(m.apply_controlword(cw::kCmdSwitchOn));  // 3
  EXPECT_EQ(m.state(), DriveState::kSwitchedOn);
  EXPECT_TRUE(m.apply_controlword(cw::kCmdEnableOperation));  // 4
  EXPECT_EQ(m.state(), DriveState::kOperationEnabled);
  EXPECT_TRUE(m.follows_command());
  EXPECT_FALSE(m.apply_controlword(cw::kCmdEnableOperation));  // stays
  EXPECT_TRUE(m.apply_controlword(cw::kCmdDisableOperation));  // 5
  EXPECT_EQ(m.state(), DriveState::kSwitchedOn);
  EXPECT_TRUE(m.apply_controlword(cw::kCmdShutdown));  // 6
  EXPECT_EQ(m.state(), DriveState::kReadyToSwitchOn);
  EXPECT_TRUE(m.apply_controlword(cw::kCmdDisableVoltage));  // 7
  EXPECT_EQ(m.state(), DriveState::kSwitchOnDisabled);

  m = in_state(DriveState::kOperationEnabled);
  EXPECT_TRUE(m.apply_controlword(cw::kCmdShutdown));  // 8
  EXPECT_EQ(m.state(), DriveState::kReadyToSwitchOn);
  m = in_state(DriveState::kOperationEnabled);
  EXPECT_TRUE(m.apply_controlword(cw::kCmdDisableVoltage));  // 9
  EXPECT_EQ(m.state(), DriveState::kSwitchOnDisabled);
  m = in_state(DriveState::kSwitchedOn);
  EXPECT_TRUE(m.apply_controlword(cw::kCmdQuickStop));  // 10
  EXPECT_EQ(m.state(), DriveState::kSwitchOnDisabled);

  m = in_state(DriveState::kOperationEnabled);
  EXPECT_TRUE(m.apply_controlword(cw::kCmdQuickStop));  // 11
  EXPECT_EQ(m.state(), DriveState::kQuickStopActive);
  EXPECT_TRUE(m.braking());
  EXPECT_FALSE(m.apply_controlword(cw::kCmdEnableOperation)) << "option code 2: no transition 16";
  m.step(false);
  EXPECT_EQ(m.state(), DriveState::kQuickStopActive);
  m.step(true);  // 12 once the axis stands still
  EXPECT_EQ(m.state(), DriveState::kSwitchOnDisabled);

  m = in_state(DriveState::kOperationEnabled);
  m.raise_fault();  // 13
  EXPECT_EQ(m.state(), DriveState::kFaultReactionActive);
  EXPECT_EQ(decode_statusword(m.statusword()), DriveState::kFaultReactionActive);
  EXPECT_FALSE(m.apply_controlword(cw::kCmdFaultReset)) << "no reset during the reaction";
  m.step(true);  // 14
  EXPECT_EQ(m.state(), DriveState::kFault);
  EXPECT_FALSE(m.apply_controlword(cw::kCmdDisableVoltage));  // bit 7 low again
  EXPECT_TRUE(m.apply_controlword(cw::kCmdFaultReset));       // 15 on the rising edge
  EXPECT_EQ(m.state(), DriveState::kSwitchOnDisabled);
}

TEST(CanCia402, FaultResetNeedsARisingEdge) {
  DriveStateMachine m = in_state(DriveState::kOperationEnabled);
  m.apply_controlword(cw::kCmdFaultReset);  // bit 7 already high before the fault
  m.raise_fault();
  m.step(true);
  ASSERT_EQ(m.state(), DriveState::kFault);
  EXPECT_FALSE(m.apply_controlword(cw::kCmdFaultReset)) << "bit 7 still high: no edge";
  EXPECT_FALSE(m.apply_controlword(cw::kCmdDisableVoltage));
  EXPECT_TRUE(m.apply_controlword(cw::kCmdFaultReset));
}

TEST(CanCia402, StatuswordOfTheDriveDecodesToItsState) {
  DriveStateMachine m;
  m.power_on();
  EXPECT_EQ(decode_statusword(m.statusword()), DriveState::kSwitchOnDisabled);
  for (std::uint16_t c : {cw::kCmdShutdown, cw::kCmdSwitchOn, cw::kCmdEnableOperation}) {
    m.apply_controlword(c);
    EXPECT_EQ(decode_statusword(m.statusword()), m.state());
  }
  EXPECT_NE(m.statusword() & sw::kVoltageEnabled, 0);
  EXPECT_NE(m.statusword() & sw::kRemote, 0);
  EXPECT_NE(m.statusword() & sw::kDriveFollowsCommand, 0);
  m.apply_controlword(cw::kCmdQuickStop);
  EXPECT_EQ(decode_statusword(m.statusword()), DriveState::kQuickStopActive);
  EXPECT_EQ(m.statusword() & sw::kQuickStop, 0) << "bit 5 low = quick stop active";
}

TEST(CanCia402, MasterWalksEveryStateToOperationEnabled) {
  // From each reachable state, the master's controlwords reach Operation enabled within 6 cycles.
  const DriveState starts[] = {DriveState::kSwitchOnDisabled, DriveState::kReadyToSwitchOn,
                               DriveState::kSwitchedOn,       DriveState::kOperationEnabled,
                               DriveState::kQuickStopActive,  DriveState::kFault};
  for (DriveState start : starts) {
    DriveStateMachine m;
    if (start == DriveState::kQuickStopActive) {
      m = in_state(DriveState::kOperationEnabled);
      m.apply_controlword(cw::kCmdQuickStop);
    } else if (start == DriveState::kFault) {
      m = in_state(DriveState::kOperationEnabled);
      m.raise_fault();
      m.step(true);
    } else {
      m = in_state(start);
    }
    ASSERT_EQ(m.state(), start);
    bool phase = false;
    int cycles = 0;
    while (decode_statusword(m.statusword()) != DriveState::kOperationEnabled && cycles < 6) {
      m.apply_controlword(controlword_toward(decode_statusword(m.statusword()),
                                             DriveState::kOperationEnabled, phase));
      phase = !phase;
      ++cycles;
    }
    EXPECT_EQ(m.state(), DriveState::kOperationEnabled) << "from " << to_string(start);
  }
}

TEST(CanCia402, MasterTakesDriveToSwitchOnDisabled) {
  DriveStateMachine m = in_state(DriveState::kOperationEnabled);
  m.apply_controlword(controlword_toward(m.state(), DriveState::kSwitchOnDisabled, false));
  EXPECT_EQ(m.state(), DriveState::kSwitchOnDisabled);
}

}  // namespace
}  // namespace needle::can::cia402
