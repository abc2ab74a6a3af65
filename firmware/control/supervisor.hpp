#pragma once
// Supervisor state machine of the needle insertion. It decides, once per control cycle, whether
// the planned path advances, whether the GP-predicted motion is followed, and whether the drives
// stay enabled. Fault stops latch; holds resume by themselves when their cause has gone.
//
//   startup --ready--> approach --at entry--> insertion --at goal--> hold (insertion complete)
//   insertion <--> hold (prediction untrusted or uncertain / tracking stale / MPC iteration cap /
//                        reference unreachable), resumes
//   hold (reference unreachable) does not resume by itself (the path does not change)
//   hold too long, or retract requested --> retract --back at entry--> hold (retracted)
//   insertion <--> hold (deadline missed in a row), resumes; more misses in a row --> fault stop
//   any mode --fault (heartbeat, EMCY, bus off, rogue sender, joint limit, non-finite data,
//              a drive in Fault)--> fault stop
//   after start-up --drive left Operation enabled / quick stop / following error--> fault stop
// A hold keeps the cause that set it while that cause cannot resume (reference unreachable):
// a later cause is logged but does not replace it.
#include <cstdint>

namespace needle::control {

enum class Mode : std::uint8_t { kStartup, kApproach, kInsertion, kHold, kRetract, kFaultStop };

enum class Reason : std::uint8_t {
  kNone,
  kReady,                 // drives enabled, tracking valid, GP window filled
  kApproachDone,          // needle tip at the entry pose
  kInsertionComplete,     // goal depth reached
  kPredictionUntrusted,   // GP standardised innovation above threshold
  kPredictionUncertain,   // GP latent std of the 150 ms prediction above threshold
  kTrackingStale,         // no valid tracker sample for too long
  kMpcIterationCap,       // solver hit its iteration cap repeatedly
  kTrustRestored,         // cause of a hold gone for long enough: resume
  kHoldTooLong,           // hold lasted longer than allowed: retract
  kRetractRequested,      // operator asked to retract
  kRetractDone,           // back at the entry pose
  kHeartbeatLost,         // a drive's heartbeat is older than allowed
  kDriveEmergency,        // EMCY from a drive
  kBusOff,                // CAN controller bus off
  kJointLimit,            // measured joint state outside its limits
  kNonFiniteData,         // NaN/Inf in measurements or controller output
  kMpcInfeasible,         // state constraints had to be softened beyond tolerance
  kRogueSender,           // a second sender on a drive's or the tracker's identifier (spoofing)
  kReferenceUnreachable,  // CLIK could not make a joint reference within limits for the path
  kDriveFault,            // a drive's statusword says Fault or Fault reaction active
  kDriveQuickStop,        // a drive's statusword says Quick stop active
  kDriveDisabled,         // a drive left Operation enabled after start-up (no fault, no quick stop)
  kFollowingError,        // measured joint motion differs from the commanded one (brake, seizure)
  kDeadlineMiss,          // the loop missed its deadline several cycles in a row
  kCommandNotSent,        // the last command did not reach the bus whole
  kTipErrorTooLarge,      // in insertion, the measured tip left its reference by more than allowed
  kMpcStateRowsViolated,  // the fast-gradient MPC's solution leaves a joint position/velocity row
  kLast = kMpcStateRowsViolated,
};

const char* mode_name(Mode mode);
const char* reason_name(Reason reason);

// Thresholds; all times in control cycles of Ts.
struct SupervisorConfig {
  double innovation_threshold = 4.0;     // |standardised innovation| above this is suspect
  std::uint32_t innovation_strikes = 3;  // consecutive suspect samples before holding
  // The prediction's own uncertainty (latent std at the horizon's end, largest position axis):
  // it grows while no sample arrives; 1 mm is ten times the tracker noise.
  double max_prediction_std_mm = 1.0;
  std::uint32_t tracking_stale_cycles = 30;  // 150 ms without a valid sample: stale
  std::uint32_t resume_cycles = 40;          // 200 ms of trusted data before resuming
  std::uint32_t mpc_cap_strikes = 5;         // consecutive iteration caps before holding
  // CLIK's largest Cartesian error of its joint reference against the composed path (the joint
  // limits or the reach stop it): nominally micrometres; beyond this the path cannot be followed.
  double max_reference_error_mm = 5.0;
  std::uint32_t max_hold_cycles = 2000;  // 10 s in an unplanned hold: retract
  // Largest |measured - expected| joint velocity after one cycle, expected from the last
  // measurement (of the cycle before) and the acceleration commanded for that cycle
  // (firmware/control/controller.cpp). Measured (tests/fault/README.md): fault-free insertion
  // < 0.01 rad/s; 1 % frame loss up to 0.14 rad/s (a lost command: the drive keeps the last
  // torque). A gross deviation only: a joint braked or seized while moving faster than this,
  // or running away; a drive that leaves Operation enabled is caught by its statusword.
  double max_following_error_rad_s = 0.25;
  // Measured tip against its composed reference during the insertion (nominally ~0.1 mm):
  // beyond this the insertion is no longer within its accuracy; the hold latches (waiting does
  // not undo a deviation in tissue) and retracts after max_hold_cycles.
  double max_tip_error_mm = 1.0;
  std::uint32_t deadline_miss_hold_cycles = 3;   // misses in a row: hold (the plan is late)
  std::uint32_t deadline_miss_stop_cycles = 10;  // misses in a row: fault stop (50 ms late)
};

// What the supervisor is told every cycle (already validated by the loop).
struct SupervisorInputs {
  bool drives_enabled = false;
  bool gp_window_filled = false;
  bool new_tracker_sample = false;        // a valid sample entered the GP this cycle
  double innovation = 0.0;                // standardised innovation of that sample
  double prediction_std_mm = 0.0;         // latent std of the 150 ms prediction (0: none yet)
  std::uint32_t tracking_age_cycles = 0;  // cycles since the last valid tracker sample
  bool approach_done = false;
  bool insertion_done = false;
  bool retract_done = false;
  bool retract_requested = false;
  bool mpc_iteration_cap = false;
  bool mpc_infeasible = false;
  bool mpc_state_rows_violated =
      false;                      // fast-gradient solver: its input-box solution is not admissible
  bool reference_failed = false;  // CLIK produced no valid reference this cycle
  double reference_error_mm = 0.0;  // CLIK's largest position error over the horizon
  bool heartbeat_lost = false;
  bool drive_emergency = false;
  bool bus_off = false;
  bool rogue_sender = false;  // spoofing detected on the bus: no frame can be trusted any more
  bool joint_limit_violated = false;
  bool non_finite_data = false;
  // Drive supervision from every drive's statusword of this cycle (drives_enabled above: every
  // drive in Operation enabled).
  bool drive_fault = false;            // some drive in Fault or Fault reaction active
  bool drive_quick_stop = false;       // some drive in Quick stop active
  double following_error_rad_s = 0.0;  // NaN: motion not known, counts as too large
  bool deadline_missed = false;        // the previous cycle finished after its deadline
  bool command_not_sent = false;       // the previous cycle's command did not go out whole
  double tip_error_mm = 0.0;           // measured tip vs its reference (NaN: unknown, too large)
};

// What the loop does this cycle.
struct SupervisorOutputs {
  Mode mode = Mode::kStartup;
  bool advance_path = false;       // path time moves on (approach, insertion, retract)
  bool reverse_path = false;       // path time runs backwards (retract)
  bool follow_prediction = false;  // reference displaced by the GP's predicted target motion
  bool drives_enabled = false;     // false only in fault stop (brakes on, torque off)
};

struct Transition {
  std::uint64_t cycle;
  Mode from;
  Mode to;
  Reason reason;
};

// Fixed-size ring of the most recent transitions; `total` counts every transition ever made.
struct TransitionLog {
  static constexpr int kCapacity = 64;
  Transition entries[kCapacity] = {};
  std::uint64_t total = 0;
  // i = 0 is the oldest entry still held.
  int size() const { return total < kCapacity ? static_cast<int>(total) : kCapacity; }
  const Transition& at(int i) const;
  void push(const Transition& transition);
};

class Supervisor {
 public:
  explicit Supervisor(const SupervisorConfig& config = SupervisorConfig{});

  // One decision per control cycle.
  SupervisorOutputs step(const SupervisorInputs& inputs);

  Mode mode() const { return mode_; }
  // Cause of the current hold or fault stop (kNone otherwise).
  Reason hold_reason() const { return hold_reason_; }
  const TransitionLog& log() const { return log_; }
  std::uint64_t cycle() const { return cycle_; }

 private:
  void enter(Mode mode, Reason reason);
  Reason fault_reason(const SupervisorInputs& inputs) const;
  Reason distrust_reason(const SupervisorInputs& inputs);
  bool trust_restored(const SupervisorInputs& inputs);

  SupervisorConfig config_;
  Mode mode_ = Mode::kStartup;
  Mode resume_mode_ = Mode::kInsertion;  // where an unplanned hold returns to
  Reason hold_reason_ = Reason::kNone;
  Reason last_cause_ = Reason::kNone;  // the last cause logged (a latched hold keeps hold_reason_)
  std::uint32_t innovation_strikes_ = 0;
  std::uint32_t mpc_cap_strikes_ = 0;
  std::uint32_t trusted_cycles_ = 0;
  std::uint32_t hold_cycles_ = 0;
  std::uint32_t deadline_misses_in_row_ = 0;
  std::uint64_t cycle_ = 0;
  TransitionLog log_;
};

}  // namespace needle::control
