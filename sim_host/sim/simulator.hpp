#pragma once
// The LBR Med 7 simulator assembled from a scenario: the rigid-body plant behind seven CiA 402
// drive nodes and the tracker node (sim_host/nodes' NodeHost), on one CAN port through
//   nodes -> FaultInjectingPort -> [CandumpLogPort] -> bus port (SocketCAN or in-process).
// The candump log therefore shows the bus as it really was (after send faults, before receive
// faults). Logs (when log_dir is set): bus.log (candump), joints.csv, tracker_truth.csv.
#include <memory>
#include <string>

#include "sim_host/nodes/node_host.hpp"
#include "sim_host/sim/candump_log.hpp"
#include "sim_host/sim/fault_injecting_port.hpp"
#include "sim_host/sim/joint_state_csv.hpp"
#include "sim_host/sim/rigid_body_plant.hpp"
#include "sim_host/sim/scenario.hpp"
#include "sim_host/sim/target_tracker_source.hpp"

namespace needle::sim {

struct SimulatorOptions {
  ClockMode clock = ClockMode::kLockstep;
  std::string log_dir;            // empty: no logs
  std::string interface = "sim";  // name in the candump log
};

class Simulator {
 public:
  // Throws ScenarioError / std::runtime_error on a bad scenario or unwritable logs.
  Simulator(const Scenario& scenario, hal::CanPort& bus,
            SimulatorOptions options = SimulatorOptions());
  ~Simulator();

  void power_on();
  // One pass of the node host (waits up to timeout_us for frames), then the scheduled faults.
  bool run_once(std::int64_t timeout_us);
  // Flushes the logs and writes the tracker truth (also done by the destructor).
  void finish();

  // A real drive fault: state machine to Fault, EMCY with `emcy_code`.
  void raise_drive_fault(int joint, std::uint16_t emcy_code);

  NodeHost& host() { return *host_; }
  RigidBodyPlant& plant() { return *plant_; }
  TargetTrackerSource& tracker() { return *tracker_; }
  FaultInjectingPort& faults() { return *fault_port_; }
  const Scenario& scenario() const { return scenario_; }
  double now_s() const { return host_->now_s(); }

 private:
  void apply_timed_faults();

  Scenario scenario_;
  SimulatorOptions options_;
  robot::DynamicsParameters parameters_;  // the truth (own copy: friction may be switched off)
  std::unique_ptr<RigidBodyPlant> plant_;
  std::unique_ptr<TargetTrackerSource> tracker_;
  std::unique_ptr<CandumpLogPort> log_port_;
  std::unique_ptr<FaultInjectingPort> fault_port_;
  std::unique_ptr<JointStateCsv> joint_csv_;
  std::unique_ptr<NodeHost> host_;
  std::vector<bool> timed_done_;
  std::vector<bool> timed_ended_;
  bool finished_ = false;
};

}  // namespace needle::sim
