#pragma once
// The target motion handed to CLIK (SI: m, rad, per second), from the GP's horizon prediction
// (mm, deg relative to p_goal) or, for the reactive baseline, from the last measurement held.
//
// Blending: the supervisor switches following the prediction on and off; the motion is then
// scaled by s(t) ramping linearly between 0 and 1 (s_k = blend_first + k Ts blend_rate, clamped),
// and the rate carries the ramp's derivative, d(s p)/dt = s dp/dt + (ds/dt) p, so the reference
// stays consistent with its velocity.
#include "firmware/clik/clik_types.hpp"
#include "firmware/gp/motion_predictor.hpp"

namespace needle::control {

struct MotionBlend {
  double first = 1.0;       // s at horizon point 0
  double rate_per_s = 0.0;  // ds/dt (sign: fading in > 0, out < 0)
};

// GP coordinates (mm, deg) -> SI (m, rad).
gp::Coordinates coordinates_to_si(const gp::Coordinates& mm_deg);

void motion_from_prediction(const gp::HorizonPrediction& prediction, const MotionBlend& blend,
                            clik::PredictedTargetMotion& out);

// Reactive baseline: the last measured coordinates (mm, deg) held over the horizon, zero rate.
void motion_held(const gp::Coordinates& last_measurement, const MotionBlend& blend,
                 clik::PredictedTargetMotion& out);

// True when every entry is finite.
bool is_finite(const clik::PredictedTargetMotion& motion);

}  // namespace needle::control
