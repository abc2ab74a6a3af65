#pragma once
// A simulator scenario: which arm, where the target is, how it moves, how the tracker sees it,
// and which faults happen when. Read from JSON (format "needle-sim-scenario", version 1; the
// default is sim_host/sim/scenarios/default.json). Every key is checked: unknown keys, wrong
// types and out-of-range values are errors naming the file and the key (a typo never passes
// silently as a default).
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "firmware/common/dimensions.hpp"
#include "sim_host/motion/breathing_motion.hpp"
#include "sim_host/sim/fault_injecting_port.hpp"
#include "sim_host/sim/rigid_body_plant.hpp"
#include "sim_host/sim/target_tracker_source.hpp"

namespace needle::sim {

class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class ParameterSet { kIiwa7, kIiwa7LbrStack, kMed7Cad };
const robot::DynamicsParameters& parameters_of(ParameterSet set);

enum class MotionSource { kBreathing, kTrace };

// Faults that are not frame rules: at a time, on a node.
struct TimedFault {
  enum class Kind { kDriveFault, kEmcy, kSilenceNode, kBusOff, kSpoofFeedback, kSpoofCommand };
  Kind kind = Kind::kDriveFault;
  double at_s = 0.0;
  double until_s = -1.0;  // kSilenceNode / kBusOff / kSpoof*: ends at until_s (< 0: never)
  std::uint8_t node = 1;
  std::uint16_t emcy_code = 0x1000;  // generic error
  double offset_rad = 0.01;          // kSpoofFeedback: the rogue's position offset
  double torque_Nm = 5.0;            // kSpoofCommand: the rogue's torque command
};

struct Scenario {
  std::string source;  // file it came from (messages)
  std::string comment;
  double duration_s = 180.0;  // length of the generated motion (the tracker holds its end after)
  std::uint64_t seed = 1;
  double sync_period_s = kSamplePeriod_s;  // a file may only repeat the controller's Ts

  ParameterSet parameter_set = ParameterSet::kIiwa7;
  bool friction = true;  // false: the set's friction is zeroed (energy tests)
  RigidBodyPlantConfig plant;
  std::array<double, kJoints> initial_q_deg{0, 30, 0, -60, 0, 60, 0};

  robot::Pose goal;  // p_goal in the base frame
  MotionSource motion = MotionSource::kBreathing;
  BreathingConfig breathing;         // kBreathing (duration, rate, noise fields unused)
  std::string trace_file;            // kTrace: absolute, or relative to the scenario file
  bool trace_subtract_first = true;  // kTrace: displacement = row - first row
  TrackerMeasurementConfig tracker;  // seed derived from `seed`

  std::vector<FrameFault> frame_faults;
  std::vector<TimedFault> timed_faults;
};

Scenario parse_scenario(const std::string& json_text, const std::string& source_name,
                        const std::string& base_dir = ".");
Scenario load_scenario(const std::string& path);

// The relative motion the scenario asks for (generated or read from its trace file).
codegen::Trace scenario_motion(const Scenario& scenario);

}  // namespace needle::sim
