#pragma once
// Slows a lockstep run down to a chosen number of simulated seconds per wall-clock second, so
// a person (or the browser test) can watch it on the operator display. It sleeps between
// cycles, outside the controller's step(); 0 leaves the run unpaced.
#include <chrono>

namespace needle::display {

class Pacer {
 public:
  explicit Pacer(double simulated_s_per_wall_s) : rate_(simulated_s_per_wall_s) {}
  // Call once per cycle with the cycle's simulated time; t going backwards restarts the pace.
  void wait(double sim_t_s);

 private:
  double rate_;
  bool started_ = false;
  double origin_sim_s_ = 0.0;
  std::chrono::steady_clock::time_point origin_wall_;
};

}  // namespace needle::display
