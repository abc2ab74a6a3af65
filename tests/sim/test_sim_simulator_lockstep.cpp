// The assembled simulator (default scenario, rigid-body truth) against the HAL's robot interface
// over an in-process bus, lockstep: start-up and enable, gravity compensation with the TRUE
// parameters holds the arm while the controller's Med 7 model lets it sag (the model error the
// simulator exists for), tracker samples with their dropouts, a scheduled drive fault raises
// EMCY, and the logs (candump, joint CSV, tracker truth) are written and consistent.
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <thread>

#include "codegen/trace/trace.hpp"
#include "firmware/robot/dynamics.hpp"
#include "hal/port/in_process_bus.hpp"
#include "hal/robot/robot_interface.hpp"
#include "sim_host/sim/simulator.hpp"

namespace needle::sim {
namespace {

using can::cia402::DriveState;

class SimulatorThread {
 public:
  SimulatorThread(const Scenario& s, hal::CanPort& port, const std::string& log_dir) {
    SimulatorOptions o;
    o.log_dir = log_dir;
    o.interface = "vcan0";
    sim_ = std::make_unique<Simulator>(s, port, o);
  }
  ~SimulatorThread() { stop(); }
  void start() {
    sim_->power_on();
    running_ = true;
    thread_ = std::thread([this] {
      while (running_) sim_->run_once(2000);
    });
  }
  void stop() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
  }
  Simulator& sim() { return *sim_; }  // only while stopped

 private:
  std::unique_ptr<Simulator> sim_;
  std::atomic<bool> running_{false};
  std::thread thread_;
};

robot::JointVector joints(const std::array<double, kJoints>& a) {
  return Eigen::Map<const robot::JointVector>(a.data());
}

TEST(SimSimulatorLockstep, TrueModelHoldsMed7ModelSagsFaultRaisesEmcyLogsWritten) {
  Scenario scenario = load_scenario(NEEDLE_DEFAULT_SCENARIO);
  scenario.duration_s = 10.0;
  scenario.tracker.dropout_probability = 0.05;
  TimedFault fault;
  fault.kind = TimedFault::Kind::kDriveFault;
  fault.node = 3;
  fault.at_s = 2.2;
  fault.emcy_code = 0x5530;
  scenario.timed_faults.push_back(fault);
  const std::string log_dir =
      (std::filesystem::temp_directory_path() / "needle_sim_lockstep_test").string();
  std::filesystem::remove_all(log_dir);

  hal::InProcessBus bus;
  SimulatorThread simulator(scenario, bus.open_port(), log_dir);
  hal::RobotInterfaceConfig config;
  config.feedback_timeout_us =
      5'000'000;  // lockstep: waiting is the synchronisation (Debug is slow)
  hal::RobotInterface robot(bus.open_port(), config);
  simulator.start();
  ASSERT_EQ(robot.start_up(), hal::HardwareReturn::kOk);
  double now_s = 0.0;
  robot.request_enable(true);
  ASSERT_EQ(robot.run_until_drives(DriveState::kOperationEnabled, now_s), hal::HardwareReturn::kOk);

  hal::JointState state;
  hal::JointCommand command;
  int tracker_samples = 0;
  auto cycle = [&](const robot::DynamicsParameters& model) {
    const hal::HardwareReturn r = robot.read(now_s, state);
    can::TrackerSample sample;
    while (robot.next_tracker_sample(sample)) ++tracker_samples;
    // Gravity compensation plus joint damping (the arm sagged while the drives enabled with 0 Nm).
    const robot::JointVector damping = (robot::JointVector() << 20, 20, 10, 10, 5, 2, 2).finished();
    const robot::JointVector tau = robot::gravity_torque(model, joints(state.position_rad)) -
                                   damping.cwiseProduct(joints(state.velocity_rad_s));
    for (int j = 0; j < kJoints; ++j) command.torque_Nm[static_cast<std::size_t>(j)] = tau(j);
    robot.write(command);
    now_s += 0.005;
    return r;
  };
  for (int k = 0; k < 120; ++k)
    ASSERT_EQ(cycle(robot::iiwa7_parameters()), hal::HardwareReturn::kOk) << k;
  const robot::JointVector q0 = joints(state.position_rad);  // settled
  for (int k = 0; k < 200; ++k)
    ASSERT_EQ(cycle(robot::iiwa7_parameters()), hal::HardwareReturn::kOk) << k;
  const double drift_true = (joints(state.position_rad) - q0).cwiseAbs().maxCoeff();
  const robot::JointVector q1 = joints(state.position_rad);
  for (int k = 0; k < 60; ++k)
    ASSERT_EQ(cycle(robot::med7_cad_parameters()), hal::HardwareReturn::kOk) << k;
  const double drift_model = (joints(state.position_rad) - q1).cwiseAbs().maxCoeff();
  std::printf(
      "[ measured ] drift with true-model gravity compensation over 1 s: %.2e rad; with the Med 7 "
      "model over 0.3 s: %.2e rad\n",
      drift_true, drift_model);
  EXPECT_LT(drift_true, 1e-3);
  EXPECT_GT(drift_model, 10.0 * drift_true) << "the controller's model is not the truth";

  // The scheduled drive fault (node 3 at 2.2 s of node time) comes as EMCY and a faulted drive.
  // Until 0.1 s past it, and then (a loaded machine, CI under ASan) until the EMCY has been seen,
  // at most 1 s; a few cycles more so the faulted status word has arrived too.
  while (now_s < 2.3 || (robot.health().emcy_count[2] == 0 && now_s < 3.2))
    cycle(robot::iiwa7_parameters());
  for (int k = 0; k < 4; ++k) cycle(robot::iiwa7_parameters());
  const hal::RobotHealth health = robot.health();
  EXPECT_EQ(health.last_emcy_code[2], 0x5530);
  EXPECT_GE(health.emcy_count[2], 1u);
  EXPECT_EQ(health.drive_state[2], DriveState::kFault);
  EXPECT_EQ(health.drive_state[1], DriveState::kOperationEnabled);
  EXPECT_EQ(health.master.rejects.total() - health.master.rejects.sequence_gaps, 0u);
  EXPECT_EQ(health.master.unexpected, 0u);

  simulator.stop();
  Simulator& sim = simulator.sim();
  sim.finish();
  // Tracker: every sent sample arrived; dropouts show as the tracker assembler's gaps.
  EXPECT_EQ(static_cast<std::uint32_t>(tracker_samples), sim.host().tracker().samples_sent());
  EXPECT_EQ(sim.tracker().samples().size(),
            sim.host().tracker().samples_sent() + sim.tracker().lost_count());
  EXPECT_NEAR(static_cast<double>(health.tracker.rejects.sequence_gaps),
              static_cast<double>(sim.tracker().lost_count()), 1.0);

  // Logs.
  const codegen::Trace truth = codegen::read_trace(log_dir + "/tracker_truth.csv");
  EXPECT_EQ(truth.size(), sim.tracker().samples().size());
  std::ifstream joints_csv(log_dir + "/joints.csv");
  std::string line;
  std::uint64_t rows = 0;
  std::getline(joints_csv, line);
  while (std::getline(joints_csv, line)) ++rows;
  EXPECT_EQ(rows, sim.host().counters().syncs) << "one row per SYNC period";
  std::ifstream bus_log(log_dir + "/bus.log");
  std::uint64_t lines = 0, syncs = 0, bad = 0;
  std::int64_t previous_us = 0;
  while (std::getline(bus_log, line)) {
    std::int64_t t_us = 0;
    std::string iface;
    can::CanFrame f;
    if (!parse_candump_line(line, t_us, iface, f)) {
      ++bad;
      continue;
    }
    EXPECT_GE(t_us, previous_us) << "time stamps never go back";
    previous_us = t_us;
    syncs += f.id == 0x080;
    ++lines;
  }
  EXPECT_EQ(bad, 0u);
  EXPECT_EQ(syncs, sim.host().counters().syncs);
  EXPECT_GT(lines, 20 * syncs) << "SYNC, 14 TPDOs, 7 RPDOs per cycle and the tracker";
  std::filesystem::remove_all(log_dir);
}

}  // namespace
}  // namespace needle::sim
