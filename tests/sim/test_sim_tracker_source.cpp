// The tracker source: latency as seen on the bus (through the tracker node), dropout rate,
// occlusion window, noise statistics, the truth (against sim_host/motion's generator run
// independently), the truth file, and replay of a motion trace.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "codegen/trace/trace.hpp"
#include "firmware/can/bus_layout.hpp"
#include "firmware/can/codec.hpp"
#include "firmware/can/tracker_assembler.hpp"
#include "firmware/robot/pose.hpp"
#include "firmware/robot/rotation.hpp"
#include "hal/port/in_process_bus.hpp"
#include "sim_host/nodes/node_host.hpp"
#include "sim_host/sim/target_tracker_source.hpp"

namespace needle::sim {
namespace {

constexpr double kDeg = robot::kPi / 180.0;

robot::Pose goal_pose() {
  return robot::make_pose(
      robot::rotation_from_euler_zyx_abc(Eigen::Vector3d(0.0, 8.0, 180.0) * kDeg),
      Eigen::Vector3d(0.60, 0.05, 0.12));
}

BreathingConfig breathing() {
  BreathingConfig b;
  b.amplitude_mm = {10.0, 2.0, 3.0};
  b.angle_amplitude_deg = {0.1, 0.5, 0.1};
  b.seed = 5;
  return b;
}

TrackerMeasurementConfig default_measurement() {
  TrackerMeasurementConfig m;
  m.occlusions = {{20.0, 0.3}};
  m.seed = 11;
  return m;
}

TEST(SimTrackerSource, SamplesArePublishedOneLatencyAfterTheirTimeStamp) {
  hal::InProcessBus bus;
  hal::CanPort& node_port = bus.open_port();
  hal::CanPort& master = bus.open_port();
  TrackerMeasurementConfig m = default_measurement();
  m.dropout_probability = 0.0;
  m.occlusions.clear();
  TargetTrackerSource source(synthetic_relative_motion(breathing(), 20.0), goal_pose(), m);
  DecoupledJointPlant plant;
  NodeHostConfig config;
  config.drives = lbr_drive_parameters();
  NodeHost host(node_port, plant, source, config);
  host.power_on();
  can::CanFrame f;
  ASSERT_EQ(can::encode(can::NmtMessage{can::cia301::NmtCommand::kStart, 0}, f),
            can::CodecStatus::kOk);
  master.send(f);
  host.run_once(0);
  can::TrackerAssembler assembler;
  int samples = 0;
  std::uint8_t counter = 1;
  for (int k = 0; k < 1200; ++k) {
    ASSERT_EQ(can::encode(can::SyncMessage{counter}, f), can::CodecStatus::kOk);
    counter = can::cia301::next_sync_counter(counter);
    master.send(f);
    while (host.run_once(0)) {
    }
    const double published_s = host.now_s();
    hal::ReceivedFrame rx;
    while (master.receive(rx)) {
      can::TrackerSample s;
      if (rx.frame.id < can::kTrackerHeaderId || rx.frame.id > can::kTrackerQuaternionXyzId + 0x180)
        continue;
      if (!assembler.on_frame(rx.frame, s)) continue;
      const double stamp_s = s.timestamp_us * 1e-6;
      // First SYNC at or after stamp + latency: within one period after it.
      EXPECT_GE(published_s + 1e-9, stamp_s + 0.015) << "sample " << samples;
      EXPECT_LT(published_s, stamp_s + 0.015 + 0.005 + 1e-9) << "sample " << samples;
      EXPECT_NEAR(stamp_s, samples / 60.0, 1e-6);
      ++samples;
    }
  }
  EXPECT_NEAR(samples, (6.0 - 0.015) * 60.0, 1.5);
  EXPECT_EQ(assembler.counters().rejects.sequence_gaps, 0u);
}

TEST(SimTrackerSource, DropoutsAreLostOnTheBusAsSequenceGaps) {
  hal::InProcessBus bus;
  hal::CanPort& node_port = bus.open_port();
  hal::CanPort& master = bus.open_port();
  TrackerMeasurementConfig m = default_measurement();
  m.dropout_probability = 0.2;
  m.occlusions.clear();
  TargetTrackerSource source(synthetic_relative_motion(breathing(), 20.0), goal_pose(), m);
  DecoupledJointPlant plant;
  NodeHost host(node_port, plant, source, NodeHostConfig{});
  host.power_on();
  can::CanFrame f;
  ASSERT_EQ(can::encode(can::NmtMessage{can::cia301::NmtCommand::kStart, 0}, f),
            can::CodecStatus::kOk);
  master.send(f);
  std::uint8_t counter = 1;
  can::TrackerAssembler assembler;
  int delivered = 0;
  for (int k = 0; k < 2000; ++k) {
    ASSERT_EQ(can::encode(can::SyncMessage{counter}, f), can::CodecStatus::kOk);
    counter = can::cia301::next_sync_counter(counter);
    master.send(f);
    while (host.run_once(0)) {
    }
    hal::ReceivedFrame rx;
    can::TrackerSample s;
    while (master.receive(rx)) delivered += assembler.on_frame(rx.frame, s) ? 1 : 0;
  }
  EXPECT_EQ(static_cast<std::uint64_t>(delivered) + source.lost_count(), source.samples().size());
  EXPECT_EQ(assembler.counters().incomplete, 0u) << "a lost sample loses all four frames";
  // Each lost sample is one gap, except a trailing one not yet followed by a delivered sample.
  EXPECT_NEAR(static_cast<double>(assembler.counters().rejects.sequence_gaps),
              static_cast<double>(source.lost_count()), 1.0);
  EXPECT_GT(source.lost_count(), 0u);
}

TEST(SimTrackerSource, DropoutRateOcclusionWindowAndNoiseStatistics) {
  const double duration_s = 600.0;
  TargetTrackerSource source(synthetic_relative_motion(breathing(), duration_s), goal_pose(),
                             default_measurement());
  const int n = static_cast<int>(duration_s * 60.0);
  int lost = 0, invalid = 0, valid = 0;
  double sum[3] = {0, 0, 0}, sum2[3] = {0, 0, 0}, angle2 = 0.0;
  for (int k = 0; k < n; ++k) {
    const double t = k / 60.0;
    const TrackerPose p = source.pose(t);
    const robot::Pose truth = source.truth_pose(t);
    const bool in_window = t >= 20.0 && t < 20.3;
    if (p.lost) {
      EXPECT_FALSE(in_window) << "an occluded sample is sent (flagged), not lost";
      ++lost;
      continue;
    }
    if (!p.valid) {
      EXPECT_TRUE(in_window) << "t = " << t;
      ++invalid;
      continue;
    }
    EXPECT_FALSE(in_window) << "t = " << t;
    ++valid;
    for (int a = 0; a < 3; ++a) {
      const double e = p.position_m[static_cast<std::size_t>(a)] - truth.position_m(a);
      sum[a] += e;
      sum2[a] += e * e;
    }
    const Eigen::Quaterniond q(p.quaternion_wxyz[0], p.quaternion_wxyz[1], p.quaternion_wxyz[2],
                               p.quaternion_wxyz[3]);
    const double angle =
        Eigen::AngleAxisd(q.toRotationMatrix() * truth.rotation.transpose()).angle();
    angle2 += angle * angle;
  }
  EXPECT_EQ(invalid, 18) << "300 ms at 60 Hz: samples 1200..1217";
  // Dropouts: binomial(n - 18, 0.03); 4 sigma.
  const double p_hat = static_cast<double>(lost) / (n - 18);
  EXPECT_NEAR(p_hat, 0.03, 4.0 * std::sqrt(0.03 * 0.97 / (n - 18)));
  EXPECT_EQ(static_cast<std::uint64_t>(lost), source.lost_count());
  for (int a = 0; a < 3; ++a) {
    const double mean = sum[a] / valid;
    const double sd = std::sqrt(sum2[a] / valid - mean * mean);
    EXPECT_NEAR(mean, 0.0, 4.0 * 1e-4 / std::sqrt(valid)) << "axis " << a;
    EXPECT_NEAR(sd, 1e-4, 4.0 * 1e-4 / std::sqrt(2.0 * valid))
        << "axis " << a;  // sd of an sd estimate
  }
  // Rotation noise: a rotation vector with sd 0.01 deg per axis: E[angle^2] = 3 sd^2.
  EXPECT_NEAR(std::sqrt(angle2 / valid / 3.0), 0.01 * kDeg, 0.01 * kDeg * 0.03);
  std::printf("[ measured ] dropout rate %.4f, noise sd x %.4f mm over %d samples\n", p_hat,
              std::sqrt(sum2[0] / valid) * 1e3, valid);
}

TEST(SimTrackerSource, TruthIsTheGeneratorsMotionAroundTheGoal) {
  // sim_host/motion's generator run here independently at the tracker's own rate.
  BreathingConfig direct = breathing();
  direct.duration_s = 30.0;
  direct.sample_rate_hz = 60.0;
  direct.timestamp_jitter_s = 0.0;
  direct.noise_sd_mm = 0.0;
  direct.dropout_probability = 0.0;
  direct.with_angles = true;
  direct.base_abc_deg = {0.0, 0.0, 0.0};
  const codegen::Trace reference = generate_breathing(direct).truth;
  TargetTrackerSource source(synthetic_relative_motion(breathing(), 30.0), goal_pose(),
                             default_measurement());
  const robot::Pose goal = goal_pose();
  double worst_mm = 0.0, worst_rad = 0.0, range_mm = 0.0;
  for (std::size_t k = 0; k < reference.size(); ++k) {
    const robot::Pose truth = source.truth_pose(reference.t_s[k]);
    for (int a = 0; a < 3; ++a) {
      const double d_mm = (truth.position_m(a) - goal.position_m(a)) * 1e3;
      worst_mm = std::max(worst_mm,
                          std::fabs(d_mm - reference.position_mm[k][static_cast<std::size_t>(a)]));
      range_mm = std::max(range_mm, std::fabs(d_mm));
    }
    const auto& abc = reference.abc_deg[k];
    const Eigen::Matrix3d r_rel =
        robot::rotation_from_euler_zyx_abc(Eigen::Vector3d(abc[0], abc[1], abc[2]) * kDeg);
    worst_rad = std::max(
        worst_rad, robot::orientation_error_rad(r_rel * goal.rotation, truth.rotation).norm());
  }
  EXPECT_LT(worst_mm, 1e-4) << "1 kHz linear interpolation of a smooth curve";
  EXPECT_LT(worst_rad, 1e-6);
  EXPECT_GT(range_mm, 9.0) << "~10 mm cranio-caudal";
}

TEST(SimTrackerSource, TruthFileHoldsEverySampleInTheTraceFormat) {
  TargetTrackerSource source(synthetic_relative_motion(breathing(), 30.0), goal_pose(),
                             default_measurement());
  for (int k = 0; k < 1800; ++k) source.pose(k / 60.0);
  const std::string path =
      (std::filesystem::temp_directory_path() / "needle_sim_truth_test.csv").string();
  source.write_truth(path);
  const codegen::Trace back = codegen::read_trace(path);
  ASSERT_EQ(back.size(), 1800u) << "lost and occluded samples included";
  ASSERT_TRUE(back.has_angles);
  for (std::size_t k = 0; k < back.size(); k += 37) {
    const robot::Pose truth = source.truth_pose(back.t_s[k]);
    for (int a = 0; a < 3; ++a)
      EXPECT_NEAR(back.position_mm[k][static_cast<std::size_t>(a)], truth.position_m(a) * 1e3,
                  1e-9);
    const auto& abc = back.abc_deg[k];
    const Eigen::Matrix3d r =
        robot::rotation_from_euler_zyx_abc(Eigen::Vector3d(abc[0], abc[1], abc[2]) * kDeg);
    EXPECT_LT(robot::orientation_error_rad(truth.rotation, r).norm(), 1e-12);
  }
  std::filesystem::remove(path);
}

TEST(SimTrackerSource, ReplaysATraceByInterpolation) {
  codegen::Trace trace;
  trace.has_angles = true;
  for (int i = 0; i <= 100; ++i) {
    trace.t_s.push_back(0.1 * i);
    trace.position_mm.push_back({1.0 * 0.1 * i, -2.0 * 0.1 * i, 0.5});  // x = t mm, y = -2 t mm
    trace.abc_deg.push_back({0.0, 0.1 * 0.1 * i, 0.0});                 // B = 0.1 t deg
  }
  TrackerMeasurementConfig m;
  m.noise_sd_m = 0.0;
  m.angle_noise_sd_rad = 0.0;
  m.dropout_probability = 0.0;
  TargetTrackerSource source(trace, goal_pose(), m);
  const robot::Pose p = source.truth_pose(3.33);
  EXPECT_NEAR(p.position_m.x(), 0.60 + 3.33e-3, 1e-12);
  EXPECT_NEAR(p.position_m.y(), 0.05 - 6.66e-3, 1e-12);
  EXPECT_NEAR(p.position_m.z(), 0.12 + 0.5e-3, 1e-12);
  const Eigen::Matrix3d r_rel =
      robot::rotation_from_euler_zyx_abc(Eigen::Vector3d(0.0, 0.333, 0.0) * kDeg);
  EXPECT_LT(robot::orientation_error_rad(r_rel * goal_pose().rotation, p.rotation).norm(), 1e-12);
  // Past the end the last row is held and counted.
  const TrackerPose beyond = source.pose(12.0);
  EXPECT_NEAR(beyond.position_m[0], 0.60 + 10e-3, 1e-12);
  EXPECT_EQ(source.queries_beyond_motion(), 1u);
}

TEST(SimTrackerSource, TrackerFaultsActOnTheirWindowOnly) {
  // Noise and dropouts off: a measured sample is the truth plus what the faults add.
  TrackerMeasurementConfig m = default_measurement();
  m.dropout_probability = 0.0;
  m.noise_sd_m = 0.0;
  m.angle_noise_sd_rad = 0.0;
  m.occlusions.clear();
  TrackerFault offset;
  offset.kind = TrackerFault::Kind::kOffset;
  offset.start_s = 1.0;
  offset.duration_s = 1.0;
  offset.magnitude_mm = 20.0;
  offset.direction = {0.0, 3.0, 4.0};  // normalised: (0, 0.6, 0.8)
  TrackerFault outlier;
  outlier.kind = TrackerFault::Kind::kOutlier;
  outlier.start_s = 3.0;
  outlier.duration_s = 1.0;
  outlier.magnitude_mm = 5.0;
  TrackerFault frozen;
  frozen.kind = TrackerFault::Kind::kFrozen;
  frozen.start_s = 5.0;
  frozen.duration_s = 0.5;
  TrackerFault back;
  back.kind = TrackerFault::Kind::kTimeBackwards;
  back.start_s = 6.0;
  back.duration_s = 0.5;
  back.time_step_s = 0.25;
  TrackerFault cough;
  cough.kind = TrackerFault::Kind::kCough;
  cough.start_s = 8.0;
  cough.duration_s = 0.5;
  cough.rise_s = 0.3;
  cough.magnitude_mm = 15.0;
  cough.direction = {0.0, 0.0, 1.0};
  m.faults = {offset, outlier, frozen, back, cough};
  TargetTrackerSource with(synthetic_relative_motion(breathing(), 12.0), goal_pose(), m);
  m.faults.clear();
  const TargetTrackerSource without(synthetic_relative_motion(breathing(), 12.0), goal_pose(), m);
  auto offset_mm = [&](double t) -> Eigen::Vector3d {
    const TrackerPose p = with.pose(t);
    const Eigen::Vector3d measured(p.position_m[0], p.position_m[1], p.position_m[2]);
    const Eigen::Vector3d truth = with.truth_pose(t).position_m;
    return (measured - truth) * 1e3;
  };
  EXPECT_LT(offset_mm(0.5).norm(), 1e-9);
  EXPECT_LT((offset_mm(1.5) - Eigen::Vector3d(0.0, 12.0, 16.0)).norm(), 1e-6);
  EXPECT_LT(offset_mm(2.0).norm(), 1e-9) << "the window is [start, start + duration)";
  EXPECT_NEAR(offset_mm(3.5).norm(), 5.0, 1e-6);
  EXPECT_EQ(with.outlier_count(), 1u);
  EXPECT_TRUE(with.pose(5.2).repeat_previous);
  EXPECT_FALSE(with.pose(5.6).repeat_previous);
  EXPECT_DOUBLE_EQ(with.pose(6.1).timestamp_shift_s, -0.25);
  EXPECT_DOUBLE_EQ(with.pose(6.6).timestamp_shift_s, 0.0);
  // The cough is true motion: in the truth, risen by 15 mm after rise_s, gone after it fell.
  const double rise_mm =
      (with.truth_pose(8.4).position_m - without.truth_pose(8.4).position_m).z() * 1e3;
  EXPECT_NEAR(rise_mm, 15.0, 1e-9);
  EXPECT_LT((with.truth_pose(7.9).position_m - without.truth_pose(7.9).position_m).norm(), 1e-12);
  EXPECT_LT((with.truth_pose(8.9).position_m - without.truth_pose(8.9).position_m).norm(), 1e-12);
  EXPECT_LT(offset_mm(8.4).norm(), 1e-9) << "a cough is no measurement error";
  m.faults = {offset};
  m.faults[0].direction = {0.0, 0.0, 0.0};
  EXPECT_THROW(TargetTrackerSource(synthetic_relative_motion(breathing(), 2.0), goal_pose(), m),
               std::invalid_argument);
}

TEST(SimTrackerSource, RejectsBadConfiguration) {
  const codegen::Trace motion = synthetic_relative_motion(breathing(), 5.0);
  TrackerMeasurementConfig m;
  m.dropout_probability = 1.0;
  EXPECT_THROW(TargetTrackerSource(motion, goal_pose(), m), std::invalid_argument);
  m = TrackerMeasurementConfig{};
  m.latency_s = -0.01;
  EXPECT_THROW(TargetTrackerSource(motion, goal_pose(), m), std::invalid_argument);
  EXPECT_THROW(TargetTrackerSource(codegen::Trace{}, goal_pose(), TrackerMeasurementConfig{}),
               std::invalid_argument);
}

}  // namespace
}  // namespace needle::sim
