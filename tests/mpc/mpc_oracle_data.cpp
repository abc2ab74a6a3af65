#include "tests/mpc/mpc_oracle_data.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/test_data.hpp"

namespace needle::mpc::test {
namespace {

constexpr double kTs = kSamplePeriod_s;
constexpr double kPi = 3.14159265358979323846;

OracleData load() {
  OracleData data;
  const nlohmann::json j = needle::test::load_json("mpc_oracle_lbr.json");
  if (j.is_null()) return data;
  const auto& p = j["problem"];
  EXPECT_EQ(p["Ts"].get<double>(), kTs)
      << "the oracle was computed at another Ts than kSamplePeriod_s";
  EXPECT_EQ(p["N"].get<int>(), kHorizon)
      << "the oracle was computed with another horizon than kHorizonSteps";
  for (int i = 0; i < kJoints; ++i) {
    data.q_max(i) = p["q_max_rad"][i].get<double>();
    data.qd_max(i) = p["qd_max_rad_per_s"][i].get<double>();
    data.qdd_max(i) = p["qdd_max_rad_per_s2"][i].get<double>();
  }
  for (const char* name : {"S1_step", "S2_breathing", "S3_near_limit"}) {
    const auto& s = j["scenarios"][name];
    OracleScenario sc;
    sc.name = name;
    sc.closed_loop_cost = s["J_cl"].get<double>();
    sc.max_position_violation = s["max_plant_violation"]["position"].get<double>();
    sc.max_velocity_violation = s["max_plant_violation"]["velocity"].get<double>();
    for (const auto& e : s["steps"]) {
      OracleStep st;
      st.k = e["k"].get<int>();
      for (int i = 0; i < 2 * kJoints; ++i) st.x(i) = e["x"][i].get<double>();
      for (int r = 0; r <= kHorizon; ++r)
        for (int c = 0; c < 2 * kJoints; ++c) st.xr(r, c) = e["xr"][r][c].get<double>();
      for (int r = 0; r < kHorizon; ++r)
        for (int c = 0; c < kJoints; ++c) st.ur(r, c) = e["ur"][r][c].get<double>();
      for (int i = 0; i < kJoints; ++i) {
        st.u0(i) = e["u0"][i].get<double>();
        st.objective(i) = e["obj"][i].get<double>();
        st.n_active_u[static_cast<std::size_t>(i)] = e["n_active_u"][i].get<int>();
        st.n_active_q[static_cast<std::size_t>(i)] = e["n_active_q"][i].get<int>();
        st.n_active_qd[static_cast<std::size_t>(i)] = e["n_active_qd"][i].get<int>();
      }
      sc.steps.push_back(st);
    }
    sc.x0 = sc.steps.front().x;
    data.scenarios.push_back(std::move(sc));
  }
  return data;
}

}  // namespace

const OracleData& oracle() {
  static const OracleData data = load();
  return data;
}

void scenario_reference(const std::string& name, const JointState& x0, int step,
                        ReferenceStates& xr, ReferenceInputs& ur) {
  const double amplitude[kJoints] = {0.01, 0.02, 0.01, 0.03, 0.01, 0.02, 0.01};
  const double omega = 2.0 * kPi / 4.0;
  xr.setZero();
  ur.setZero();
  for (int i = 0; i <= kHorizon; ++i) {
    const int n = step + i;
    const double t = n * kTs;
    for (int j = 0; j < kJoints; ++j) {
      double q = x0(j), qd = 0.0, qdd = 0.0;
      if (name == "S1_step") {
        q = x0(j) + (n < 200 ? 0.3 : 0.0);
      } else if (name == "S2_breathing") {
        q = x0(j) + amplitude[j] * std::sin(omega * t);
        qd = amplitude[j] * omega * std::cos(omega * t);
        qdd = -amplitude[j] * omega * omega * std::sin(omega * t);
      } else if (j == 1) {  // S3: joint 2 steps to 125 deg, then 110 deg
        q = (n < 200 ? 125.0 : 110.0) * kPi / 180.0;
      }
      xr(i, j) = q;
      xr(i, kJoints + j) = qd;
      if (i < kHorizon) ur(i, j) = qdd;
    }
  }
}

double simulated_objective(double q0, double qd0, const HorizonPoints& q_ref,
                           const HorizonPoints& qd_ref, const HorizonInputs& u_ref,
                           const HorizonInputs& inputs) {
  // V = sum_{k<N} 1e6 eq^2 + 2e-3 eqd^2 + 2e-3 eu^2 + 1e-3 eq_N^2 + 1e-4 eqd_N^2 (oracle
  // conventions).
  double q = q0, qd = qd0, v = 0.0;
  for (int k = 0; k < kHorizon; ++k) {
    const double eq = q - q_ref(k), eqd = qd - qd_ref(k);
    const double eu = inputs(k) - u_ref(k);
    v += 1e6 * eq * eq + 2e-3 * eqd * eqd + 2e-3 * eu * eu;
    q += kTs * qd + 0.5 * kTs * kTs * inputs(k);
    qd += kTs * inputs(k);
  }
  const double eq = q - q_ref(kHorizon), eqd = qd - qd_ref(kHorizon);
  return v + 1e-3 * eq * eq + 1e-4 * eqd * eqd;
}

}  // namespace needle::mpc::test
