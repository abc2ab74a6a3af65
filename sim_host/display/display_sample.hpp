#pragma once
// One control cycle as the operator display sees it: plain data, copied through the lock-free
// ring from the control thread to the display thread (no pointers, no heap).
#include <cstdint>

#include "firmware/robot/types.hpp"

namespace needle::display {

struct DisplaySample {
  std::uint64_t cycle = 0;
  std::uint32_t run = 0;   // counts the runs of one process (predictive, reactive baseline)
  double t_s = 0.0;        // controller time
  double truth_t_s = 0.0;  // simulator (tracker) time of the measurement
  std::int64_t publish_wall_ms = 0;  // CLOCK_REALTIME when the loop published it (alarm latency)

  std::uint8_t mode = 0;    // control::Mode
  std::uint8_t reason = 0;  // control::Reason
  bool follow_prediction = false;
  bool gp_ready = false;
  bool prediction_valid = false;
  bool new_sample = false;  // a tracker measurement arrived this cycle

  // Needle tip errors and depth along the planned insertion axis.
  double err_ref_mm = 0.0, err_ref_deg = 0.0;
  double err_truth_mm = 0.0, err_truth_deg = 0.0;
  double depth_mm = 0.0, depth_plan_mm = 0.0;

  // Target motion relative to the planned goal [mm]: measured, true, GP 150 ms prediction.
  double measured_mm[3] = {};
  double truth_motion_mm[3] = {};
  double prediction_target_t_s = 0.0;  // tracker clock
  double prediction_mm[3] = {};
  double prediction_std_mm[3] = {};  // the band's sd (calibrated, noise included)
  double innovation = 0.0;           // standardised, largest |.| of this cycle's samples

  std::uint32_t tracking_age_cycles = 0;
  int tracker_samples = 0, tracker_accepted = 0;

  bool bus_off = false, heartbeat_lost = false, drive_emergency = false;
  std::uint64_t frames_lost = 0;  // cumulative

  double joint_margin_deg[kJoints] = {};  // position limit - |q|
  int mpc_iterations = 0;
  double step_us = 0.0;  // controller's own step() time
};

}  // namespace needle::display
