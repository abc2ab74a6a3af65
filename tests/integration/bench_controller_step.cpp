// Google Benchmark of the controller's step() inside the direct closed loop (default scenario,
// short insertion): one benchmark iteration = one control cycle; the simulator's part is
// excluded from the timing (PauseTiming). Reports median / p99 / max of step() and the mean
// time per stage (telemetry stage_ns, steady clock), over the cycles after the GP window filled.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "firmware/control/controller.hpp"
#include "sim_host/runner/buffered_io.hpp"
#include "sim_host/runner/run_setup.hpp"
#include "sim_host/sim/rigid_body_plant.hpp"
#include "sim_host/sim/target_tracker_source.hpp"

namespace {

using namespace needle;

class SteadyClock final : public control::StageClock {
 public:
  std::int64_t now_ns() override {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

void BM_ControllerStepClosedLoop(benchmark::State& state) {
  static runner::RunSetup setup;
  static bool prepared = false;
  if (!prepared) {
    runner::SetupOptions o;
    o.scenario_file = std::string(NEEDLE_SOURCE_DIR) + "/sim_host/sim/scenarios/default.json";
    o.approach_duration_s = 4.0;
    o.dwell_at_entry_s = 0.5;
    o.insertion_speed_m_s = 0.02;
    runner::make_setup(o, setup);
    prepared = true;
  }
  control::ControllerConfig config = setup.controller;
  config.actuation_delay_cycles = 0;
  control::Controller& controller = control::controller_instance();
  controller.configure(config);
  sim::RigidBodyPlant plant(sim::parameters_of(setup.scenario.parameter_set), setup.scenario.plant);
  sim::PlantState initial;
  for (int j = 0; j < kJoints; ++j)
    initial.q_rad(j) =
        setup.scenario.initial_q_deg[static_cast<std::size_t>(j)] * robot::kPi / 180.0;
  plant.set_state(initial);
  sim::TargetTrackerSource tracker(sim::scenario_motion(setup.scenario), setup.scenario.goal,
                                   setup.scenario.tracker);
  runner::BufferedIo io;
  SteadyClock clock;
  std::vector<double> step_us;
  double stage_sum_ns[control::kStageCount] = {};
  std::uint64_t k = 0, next_sample = 0, scored = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const double now_s = static_cast<double>(k) * kSamplePeriod_s;
    while (static_cast<double>(next_sample) / 60.0 + tracker.latency_s() <= now_s + 1e-9) {
      const double t = static_cast<double>(next_sample) / 60.0;
      const sim::TrackerPose pose = tracker.pose(t);
      if (!pose.lost) {
        control::TrackerMeasurement m;
        m.t_s = t;
        m.position_m = Eigen::Vector3d(pose.position_m[0], pose.position_m[1], pose.position_m[2]);
        m.rotation = Eigen::Quaterniond(pose.quaternion_wxyz[0], pose.quaternion_wxyz[1],
                                        pose.quaternion_wxyz[2], pose.quaternion_wxyz[3])
                         .toRotationMatrix();
        m.valid = pose.valid;
        io.push_tracker_sample(m);
      }
      ++next_sample;
    }
    control::JointMeasurements jm;
    for (int j = 0; j < kJoints; ++j) {
      jm.q_rad(j) = plant.read(j).position_rad;
      jm.qd_rad_s(j) = plant.read(j).velocity_rad_s;
    }
    jm.complete = jm.drives_enabled = true;
    io.set_joints(jm, true);
    state.ResumeTiming();
    controller.step(now_s, io, &clock);
    state.PauseTiming();
    const control::Telemetry& tel = controller.telemetry();
    if (tel.gp_ready) {
      step_us.push_back(static_cast<double>(tel.total_ns) * 1e-3);
      for (int s = 0; s < control::kStageCount; ++s)
        stage_sum_ns[s] += static_cast<double>(tel.stage_ns[s]);
      ++scored;
    }
    for (int j = 0; j < kJoints; ++j) plant.apply_torque(j, io.command().torque_Nm(j));
    plant.advance(kSamplePeriod_s);
    ++k;
    state.ResumeTiming();
  }
  state.counters["step_median_us"] = percentile(step_us, 0.5);
  state.counters["step_p99_us"] = percentile(step_us, 0.99);
  state.counters["step_max_us"] =
      step_us.empty() ? 0.0 : *std::max_element(step_us.begin(), step_us.end());
  for (int s = 0; s < control::kStageCount; ++s)
    state.counters[std::string("mean_us_") + control::stage_name(static_cast<control::Stage>(s))] =
        scored ? stage_sum_ns[s] * 1e-3 / static_cast<double>(scored) : 0.0;
  state.counters["cycles_scored"] = static_cast<double>(scored);
  state.counters["controller_bytes"] = static_cast<double>(sizeof(control::Controller));
}
// 13 s of simulated time: 6.5 s start-up, approach, start of the insertion.
BENCHMARK(BM_ControllerStepClosedLoop)->Iterations(2600)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
