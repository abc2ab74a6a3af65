#include "sim_host/sim/simulator.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>

#include "firmware/can/bus_layout.hpp"

namespace needle::sim {

Simulator::Simulator(const Scenario& scenario, hal::CanPort& bus, SimulatorOptions options)
    : scenario_(scenario),
      options_(std::move(options)),
      parameters_(parameters_of(scenario.parameter_set)) {
  if (!scenario_.friction) {
    parameters_.friction.viscous_Nm_s_rad.fill(0.0);
    parameters_.friction.coulomb_Nm.fill(0.0);
  }
  plant_ = std::make_unique<RigidBodyPlant>(parameters_, scenario_.plant);
  PlantState initial;
  for (int j = 0; j < kJoints; ++j)
    initial.q_rad(j) = scenario_.initial_q_deg[static_cast<std::size_t>(j)] * robot::kPi / 180.0;
  plant_->set_state(initial);
  tracker_ = std::make_unique<TargetTrackerSource>(scenario_motion(scenario_), scenario_.goal,
                                                   scenario_.tracker);

  hal::CanPort* below_faults = &bus;
  if (!options_.log_dir.empty()) {
    std::filesystem::create_directories(options_.log_dir);
    const bool lockstep = options_.clock == ClockMode::kLockstep;
    log_port_ = std::make_unique<CandumpLogPort>(
        bus, options_.log_dir + "/bus.log", options_.interface, [this, lockstep] {
          if (lockstep)
            return static_cast<std::int64_t>(std::llround((host_ ? host_->now_s() : 0.0) * 1e6));
          // The wall clock read once per batch of frames (NodeHost::run_once), not once per frame.
          if (host_) return host_->batch_unix_us();
          return static_cast<std::int64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                               std::chrono::system_clock::now().time_since_epoch())
                                               .count());
        });
    below_faults = log_port_.get();
    joint_csv_ = std::make_unique<JointStateCsv>(options_.log_dir + "/joints.csv");
    plant_->set_step_observer([this](const RigidBodyPlant& p) { joint_csv_->write(p); });
  }
  fault_port_ = std::make_unique<FaultInjectingPort>(
      *below_faults, [this] { return host_ ? host_->now_s() : 0.0; }, scenario_.seed * 2 + 3);
  for (const FrameFault& f : scenario_.frame_faults) fault_port_->add_rule(f);
  timed_done_.assign(scenario_.timed_faults.size(), false);
  timed_ended_.assign(scenario_.timed_faults.size(), false);

  NodeHostConfig config;
  config.clock = options_.clock;
  config.period_s = scenario_.sync_period_s;
  config.drives = lbr_drive_parameters();
  config.tracker_rate_hz = scenario_.tracker.rate_hz;
  host_ = std::make_unique<NodeHost>(*fault_port_, *plant_, *tracker_, config);
}

Simulator::~Simulator() {
  try {
    finish();
  } catch (...) {  // a destructor must not throw; finish() reports errors when called directly
  }
}

void Simulator::power_on() { host_->power_on(); }

bool Simulator::run_once(std::int64_t timeout_us) {
  const bool any = host_->run_once(timeout_us);
  apply_timed_faults();
  return any;
}

void Simulator::raise_drive_fault(int joint, std::uint16_t emcy_code) {
  host_->drive(joint).inject_fault(emcy_code, 0);
}

void Simulator::apply_timed_faults() {
  const double now = host_->now_s();
  for (std::size_t i = 0; i < scenario_.timed_faults.size(); ++i) {
    const TimedFault& f = scenario_.timed_faults[i];
    if (!timed_done_[i] && now + 1e-9 >= f.at_s) {
      timed_done_[i] = true;
      switch (f.kind) {
        case TimedFault::Kind::kDriveFault:
          raise_drive_fault(can::joint_of_node(f.node), f.emcy_code);
          break;
        case TimedFault::Kind::kEmcy:
          fault_port_->inject_emcy(f.node, f.emcy_code, 0x01);
          break;
        case TimedFault::Kind::kSilenceNode:
          fault_port_->silence_node(f.node, true);
          break;
        case TimedFault::Kind::kBusOff:
          fault_port_->force_bus_off();
          break;
        case TimedFault::Kind::kSpoofFeedback:
          fault_port_->spoof_drive_feedback(f.node, true, f.offset_rad);
          break;
        case TimedFault::Kind::kSpoofCommand:
          fault_port_->spoof_drive_command(f.node, true, f.torque_Nm);
          break;
      }
    }
    if (timed_done_[i] && !timed_ended_[i] && f.until_s >= 0.0 && now + 1e-9 >= f.until_s) {
      timed_ended_[i] = true;
      if (f.kind == TimedFault::Kind::kSilenceNode) fault_port_->silence_node(f.node, false);
      if (f.kind == TimedFault::Kind::kBusOff) fault_port_->restart();  // the controller recovers
      if (f.kind == TimedFault::Kind::kSpoofFeedback)
        fault_port_->spoof_drive_feedback(f.node, false);
      if (f.kind == TimedFault::Kind::kSpoofCommand)
        fault_port_->spoof_drive_command(f.node, false);
    }
  }
}

void Simulator::finish() {
  if (finished_) return;
  finished_ = true;
  if (log_port_) log_port_->flush();
  if (joint_csv_) joint_csv_->flush();
  if (!options_.log_dir.empty()) tracker_->write_truth(options_.log_dir + "/tracker_truth.csv");
}

}  // namespace needle::sim
