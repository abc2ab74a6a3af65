#pragma once
// One control cycle, the same for every connection of the controller (direct simulator, in-process
// CAN bus, SocketCAN): the I/O gathers this cycle's inputs, step() runs on them, the I/O sends
// the command. CycleIo is the ControllerIo whose I/O happens around step(), never inside it.
#include <functional>

#include "firmware/control/controller.hpp"
#include "firmware/control/controller_io.hpp"

namespace needle::hal {

class CycleIo : public control::ControllerIo {
 public:
  // Reads this cycle's inputs (joint states, tracker samples, bus health) at cycle time now_s.
  // True when the joint states are fresh.
  virtual bool begin_cycle(double now_s) = 0;
  // Sends what step() wrote.
  virtual void end_cycle() = 0;

 protected:
  ~CycleIo() = default;
};

struct CycleResult {
  bool fresh = false;       // joint states of this cycle arrived complete
  double compute_us = 0.0;  // step() alone
};

// Optional callbacks right around step() (tests: allocation counting).
struct CycleHooks {
  std::function<void()> before_step, after_step;
};

CycleResult run_control_cycle(CycleIo& io, control::Controller& controller, double now_s,
                              control::StageClock* clock, const CycleHooks& hooks = CycleHooks());

}  // namespace needle::hal
