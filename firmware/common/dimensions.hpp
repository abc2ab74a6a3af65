#pragma once
// Compile-time dimensions of the controller. Everything in the firmware is sized from these.
// The one definition of each: code uses these names; data files that repeat one (N and Ts in
// codegen/mpc/mpc_problem.json, sync_period_s in sim_host/sim scenario files) are refused by
// their reader when they differ.
namespace needle {
inline constexpr int kJoints = 7;                         // LBR Med 7 R800 axes A1..A7
inline constexpr int kCartesianDof = 6;                   // x, y, z and three rotation coordinates
inline constexpr int kHorizonSteps = 30;                  // MPC horizon N (inputs u_0..u_{N-1})
inline constexpr int kHorizonPoints = kHorizonSteps + 1;  // states x_0..x_N
inline constexpr double kSamplePeriod_s = 0.005;          // Ts
inline constexpr int kGpWindow = 200;                     // n_D observations per GP
inline constexpr int kGpOutputs = 6;                      // six independent GPs
}  // namespace needle
