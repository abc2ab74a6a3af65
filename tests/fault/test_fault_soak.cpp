// Endurance: a lockstep soak, closed loop on the in-process bus, with breathing and
// faults all along (3 % tracker dropouts, a 0.3 s occlusion every 30 s and a 1 s one every 120 s,
// 2 % outlier spikes of 5 mm, 1 % of the tracker frames lost, 1 % of all frames duplicated).
// Every 10 s simulated: no NaN anywhere, each GP axis's sliding-window factor against a fresh
// Cholesky factorisation of its window (relative 1e-9, as tests/gp/test_sliding_window_drift),
// the counters that must stay bounded (window size, data age, disturbance, MPC iterations,
// supervisor transitions, queue overflows), and every tracker sample accounted for
// (received = used + rejected by reason at the controller; the controller received exactly what
// the master delivered).
//
// Length: NEEDLE_SOAK_S simulated seconds (default 120 s in CI, ~15 s wall). The full hour
// (720 000 cycles):  NEEDLE_SOAK_S=3600 nice -n 19 build/host-release/tests/fault/test_fault_soak
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "tests/fault/fault_run.hpp"

namespace needle::fault {
namespace {

double soak_s() {
  const char* text = std::getenv("NEEDLE_SOAK_S");
  const double s = text != nullptr ? std::strtod(text, nullptr) : 120.0;
  return s >= 30.0 && s <= 1e5 ? s : 120.0;
}

// max |L - L_fresh| / max |L_fresh| of one axis's window.
double factor_drift(const gp::SlidingWindowGp& gp) {
  const int n = gp.size();
  const gp::QuasiPeriodicKernel& k = gp.kernel();
  Eigen::MatrixXd matrix(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      matrix(i, j) = k.value(gp.time_s(i) - gp.time_s(j)) + (i == j ? gp.noise_variance(i) : 0.0);
  const Eigen::LLT<Eigen::MatrixXd> fresh(matrix);
  const Eigen::MatrixXd l = fresh.matrixL();
  double diff = 0.0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j <= i; ++j) diff = std::fmax(diff, std::fabs(gp.factor().at(i, j) - l(i, j)));
  return diff / l.cwiseAbs().maxCoeff();
}

TEST(FaultSoak, BreathingAndFaultsForALongRunStayBoundedAndAccounted) {
  const double length_s = soak_s();
  FaultCase c;
  c.name = "soak " + std::to_string(static_cast<int>(length_s)) + " s with breathing and faults";
  c.expected = "no NaN, no factor drift, bounded counters, every sample accounted";
  c.onset_s = 20.0;
  c.duration_s = length_s;
  c.write_run_csv = false;
  c.modify = [length_s](runner::RunSetup& s) {
    sim::Scenario& sc = s.scenario;
    sc.duration_s = length_s + 20.0;
    sc.tracker.occlusions.clear();
    for (double t = 30.0; t < length_s; t += 30.0)
      sc.tracker.occlusions.push_back({t, std::fmod(t, 120.0) == 0.0 ? 1.0 : 0.3});
    sim::TrackerFault outliers;
    outliers.kind = sim::TrackerFault::Kind::kOutlier;
    outliers.start_s = 20.0;
    outliers.duration_s = length_s;
    outliers.probability = 0.02;
    sc.tracker.faults.push_back(outliers);
    sim::FrameFault lost;
    lost.action = sim::FaultAction::kDrop;
    lost.direction = sim::FaultDirection::kSend;
    lost.id = 0x090;
    lost.mask = 0x0FF;  // the tracker's 0x190..0x490
    lost.probability = 0.01;
    lost.start_s = 20.0;
    sc.frame_faults.push_back(lost);
    sim::FrameFault dup = lost;
    dup.action = sim::FaultAction::kDuplicate;
    dup.id = dup.mask = 0;
    sc.frame_faults.push_back(dup);
  };

  std::uint64_t checkpoints = 0, non_finite = 0, accounting_breaks = 0, window_short = 0;
  double worst_drift = 0.0, worst_disturbance = 0.0;
  std::uint32_t worst_age = 0;
  int worst_iterations = 0;
  std::uint64_t transitions_at_30s = 0, transitions_end = 0;
  c.on_cycle = [&](control::Controller& ctl, const control::Telemetry& tel,
                   const runner::CycleContext& ctx) {
    const bool finite =
        tel.q_rad.allFinite() && tel.qd_rad_s.allFinite() && tel.torque_Nm.allFinite() &&
        tel.prediction_150ms.allFinite() && tel.prediction_150ms_std.allFinite() &&
        tel.disturbance_rad_s2.allFinite() && std::isfinite(tel.tip_error_vs_reference_m);
    if (!finite) ++non_finite;
    worst_iterations = std::max(worst_iterations, tel.mpc_iterations);
    if (ctx.truth_t_s < 20.0) return;
    worst_age = std::max(worst_age, tel.tracking_age_cycles);
    worst_disturbance = std::fmax(worst_disturbance, tel.disturbance_rad_s2.cwiseAbs().maxCoeff());
    const control::TrackerAccounting& a = tel.tracker_accounting;
    if (a.received != a.used + a.rejected()) ++accounting_breaks;
    if (std::fabs(ctx.truth_t_s - 30.0) < 0.0025) transitions_at_30s = ctl.supervisor().log().total;
    transitions_end = ctl.supervisor().log().total;
    if (tel.cycle % 2000 != 0) return;  // every 10 s
    ++checkpoints;
    const gp::MotionPredictor& p = ctl.predictor();
    if (p.window_size() != p.config().window_samples) ++window_short;
    for (int i = 0; i < kGpOutputs; ++i)
      worst_drift = std::fmax(worst_drift, factor_drift(p.axis(i)));
  };
  const FaultOutcome o = run_fault_case(c);

  const nlohmann::json& s = o.summary;
  const std::uint64_t delivered = s["tracker_samples_received"].get<std::uint64_t>();
  const std::uint64_t overflow = s["master_rejects"]["tracker_overflow"].get<std::uint64_t>();
  char note[512];
  std::snprintf(
      note, sizeof note,
      "%llu cycles; worst factor drift %.1e; tracker: %llu received = %llu used + %llu rejected "
      "(%llu outlier, %llu flagged invalid, %llu not increasing, %llu out of range, %llu not "
      "finite); "
      "assembler %llu stale, %llu incomplete; max data age %u cycles, MPC iterations max %d; "
      "worst window sample vs truth %.2f mm",
      static_cast<unsigned long long>(o.cycles.size()), worst_drift,
      static_cast<unsigned long long>(o.accounting.received),
      static_cast<unsigned long long>(o.accounting.used),
      static_cast<unsigned long long>(o.accounting.rejected()),
      static_cast<unsigned long long>(o.accounting.rejected_outlier),
      static_cast<unsigned long long>(o.accounting.rejected_flagged_invalid),
      static_cast<unsigned long long>(o.accounting.rejected_not_increasing),
      static_cast<unsigned long long>(o.accounting.rejected_out_of_range),
      static_cast<unsigned long long>(o.accounting.rejected_not_finite),
      static_cast<unsigned long long>(s["tracker_assembler"]["stale"].get<std::uint64_t>()),
      static_cast<unsigned long long>(s["tracker_assembler"]["incomplete"].get<std::uint64_t>()),
      worst_age, worst_iterations, o.worst_window_error_mm);
  add_table_row(c, o, note);
  std::printf("soak: %s\n", note);

  EXPECT_EQ(o.cycles.size(), static_cast<std::size_t>(std::llround(length_s / kSamplePeriod_s)));
  EXPECT_EQ(non_finite, 0u);
  EXPECT_GE(checkpoints, static_cast<std::uint64_t>(length_s / 10.0) - 3);
  EXPECT_LT(worst_drift, 1e-9) << "sliding-window factor drifted from a fresh factorisation";
  EXPECT_EQ(window_short, 0u) << "the GP window did not stay full";
  EXPECT_EQ(accounting_breaks, 0u);
  // The controller took exactly what the master delivered (nothing left over at the end beyond
  // one cycle's worth), and the master's queue never overflowed.
  EXPECT_EQ(overflow, 0u);
  EXPECT_LE(delivered - o.accounting.received, 4u);
  EXPECT_GE(delivered, o.accounting.received);
  // Outliers: none in the window (each window sample within 1 mm of the truth: the noise is
  // 0.1 mm), and the gate took no more than the simulator sent; some of those were lost with a
  // frame (1 % frame loss: ~4 % of the samples incomplete), hence not exact equality here
  // (test_fault_tracker checks the exact count without frame loss).
  EXPECT_GT(o.window_checks, static_cast<std::uint64_t>(length_s));
  EXPECT_LT(o.worst_window_error_mm, 1.0) << "an outlier entered the GP window";
  const auto sent_outliers = s["tracker_outliers_sent"].get<std::uint64_t>();
  EXPECT_LE(o.accounting.rejected_outlier, sent_outliers);
  EXPECT_GE(static_cast<double>(o.accounting.rejected_outlier),
            0.9 * static_cast<double>(sent_outliers));
  EXPECT_EQ(s["master_rejects"]["conflicting"].get<int>(), 0) << "duplicates taken for spoofing";
  // No feedback frame is lost on purpose here. Lockstep still waits in wall time: a starved host
  // (the full hour run under nice 19 next to a build) shows as a few late feedback sets, which
  // the controller bridges by prediction (4 in a row would stop it, caught below). Bounded.
  EXPECT_LE(s["missing_feedback"].get<int>(), 14 * 8);
  // Bounded: data age below the longest gap (1 s occlusion + a dropout or two), disturbance
  // within its clamp, no supervisor chatter once the insertion is done (planned hold).
  EXPECT_LE(worst_age, 220u);
  EXPECT_LE(worst_disturbance, 50.0);
  EXPECT_LE(transitions_end - transitions_at_30s, 0u);
  EXPECT_EQ(o.final_reason(), "insertion_complete");
  EXPECT_TRUE(o.limits_respected());
  EXPECT_LT(o.summary["final_hold_tip_to_goal_mm"]["max"].get<double>(), 1.0);
}

}  // namespace
}  // namespace needle::fault
