#pragma once
// The firmware's two heavy kernels and its whole control step run on a fixed, self-contained
// workload, so that their cost can be counted the same way on every target: on the host under
// callgrind (tests/timing/kernel_timing_driver.cpp) and on the Cortex-M7 under QEMU's instruction
// counter (firmware/target/cortex_m7/timing_main.cpp). Each measured region is framed by the
// caller's RegionMeter; nothing here does I/O.
//  - MPC: the 7 joints from rest, double-integrator plant, 400 control steps: first towards a
//    reference 1 rad ahead (input bounds active, then every velocity row while the joints cruise
//    at their limits), then towards a reference 0.1 rad beyond each joint's position limit (from
//    full speed the horizon sees the limit too late: softened QPs, the solver's costliest solves).
//    One region per TrackingMpc::step().
//  - GP: the motion predictor (six axes, 200 bins of 50 ms) fed a 60 Hz breathing pose; once the
//    window is full, 400 control cycles of 5 ms, each one region: the sample update when a sample
//    is due (one cycle in three or four), the trim of one axis's oldest bin (as the controller
//    does it, MotionPredictorConfig::deferred_work), then the horizon prediction with the 150 ms
//    variance.
//  - Controller: the whole Controller::step() (read, GP, CLIK over the horizon, MPC, linearisation,
//    supervisor) holding a needle pose while the target breathes (60 Hz tracker samples, 0.1 mm
//    noise), the plant following the commanded accelerations exactly. After 16 s (the GP window
//    full, the motion followed) 800 cycles are measured, each one region.
//  - Controller at the limits: the same with every joint 2 mrad inside a position limit, so the
//    breathing asks for more range than the joints have: the CLIK locks joints at their
//    reference limits (1 mrad inside) in most cycles and the others take the task. Every cycle
//    must converge and keep the plant within robot::kStateCheckSlack of the limits.
namespace needle::timing {

class RegionMeter {
 public:
  virtual void begin() = 0;
  virtual void end() = 0;

 protected:
  ~RegionMeter() = default;
};

struct KernelTimingResult {
  int regions = 0;
  int failures =
      0;  // MPC steps capped / GP samples rejected / controller cycles not following the motion
  int constrained = 0;  // controller cycles whose MPC left the unconstrained check
  int locked = 0;       // controller cycles whose references held a joint at its limit
};

KernelTimingResult run_mpc_timing(RegionMeter& meter);
KernelTimingResult run_gp_timing(RegionMeter& meter);
KernelTimingResult run_controller_timing(RegionMeter& meter);
KernelTimingResult run_controller_limits_timing(RegionMeter& meter);

}  // namespace needle::timing
