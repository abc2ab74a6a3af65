#pragma once
// Drive side of the CiA 402 device-control state machine, as a simulated (or embedded) drive
// runs it: controlwords in, state and statusword out. Time enters only through step(), once per
// control period, so the machine behaves the same in lockstep and in real time.
#include <cstdint>

#include "firmware/can/cia402.hpp"

namespace needle::can::cia402 {

class DriveStateMachine {
 public:
  // Quick stop option code 2 (CiA 402 0x605A): brake on the quick-stop ramp, then switch on
  // disabled. The fault reaction also brakes until the axis is at rest.
  DriveStateMachine() = default;

  // Transitions 0 and 1: power on, self-initialisation done.
  void power_on();

  // A validated controlword (one per RPDO). Returns true when it caused a transition.
  bool apply_controlword(std::uint16_t controlword);

  // Transition 13: a fault was detected (from any state except Fault itself).
  void raise_fault();

  // Once per period: finishes quick stop (12) and fault reaction (14) once `axis_at_rest`.
  void step(bool axis_at_rest);

  DriveState state() const { return state_; }
  std::uint16_t statusword() const;
  // The power stage follows the commanded value only in Operation enabled.
  bool follows_command() const { return state_ == DriveState::kOperationEnabled; }
  // Quick stop and fault reaction: the drive itself brakes the axis.
  bool braking() const {
    return state_ == DriveState::kQuickStopActive || state_ == DriveState::kFaultReactionActive;
  }
  // The holding brake is applied (power stage off) in every other state.
  bool brake_applied() const { return !follows_command() && !braking(); }
  std::uint32_t transitions() const { return transitions_; }

  void set_warning(bool warning) { warning_ = warning; }
  void set_internal_limit_active(bool active) { internal_limit_ = active; }

 private:
  void go(DriveState next);

  DriveState state_ = DriveState::kNotReadyToSwitchOn;
  bool last_fault_reset_bit_ = false;
  bool warning_ = false;
  bool internal_limit_ = false;
  std::uint32_t transitions_ = 0;
};

}  // namespace needle::can::cia402
