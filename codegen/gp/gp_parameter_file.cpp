#include "codegen/gp/gp_parameter_file.hpp"

#include <cstdio>
#include <sstream>

#include "codegen/param_file/param_file.hpp"

namespace needle::codegen {
namespace {
constexpr const char* kAxisNames[kGpOutputs] = {"x_mm",   "y_mm",   "z_mm",
                                                "rx_deg", "ry_deg", "rz_deg"};
constexpr const char* kKernel =
    "c*exp(-tau^2/(2 l^2))*exp(-2 sin^2(pi tau/p)/lp^2) + sn2*delta (scikit-learn "
    "ConstantKernel*RBF*ExpSineSquared+White)";
// Plausibility limits across fields: what the supervisor needs to still see a 5 mm marker swap
// and a 15 mm cough (firmware/control/supervisor.hpp: a sample is suspect when its standardised
// innovation exceeds 4). The innovation is standardised by sqrt(noise + latent variance), widened
// by the innovation calibration by at most 2 (firmware/gp/innovation_calibration.hpp): a swap of
// 5 mm stays above 4 sigma only while the noise std is below 5 / 4 / 2 = 0.625 mm; with the
// latent part and a factor 1.25 of margin the noise std may be at most 0.5 mm (the tracker's is
// 0.1 mm: fitted noise variances are ~0.01 mm^2). A noise above the signal variance explains
// every motion as noise. The window must hold enough samples at a spacing of at least one
// control period to span one breathing period (3..60 breaths per minute).
constexpr double kMaxNoiseVariance = 0.25;  // mm^2 (position axes) and deg^2 (rotation axes)
constexpr int kMinWindowSamples = 20;
constexpr double kMinSpacing_s = kSamplePeriod_s;  // one control period
constexpr double kMinPeriod_s = 1.0, kMaxPeriod_s = 20.0;

void check_plausible(const PayloadReader& axis, const gp::QuasiPeriodicHyperparameters& h,
                     double window_span_s) {
  auto fail = [&](const std::string& what) { throw ParamFileError(axis.path() + ": " + what); };
  if (h.noise_variance > h.signal_variance) {
    fail("noise_variance " + std::to_string(h.noise_variance) + " above signal_variance " +
         std::to_string(h.signal_variance) + ": the GP would explain the motion as noise");
  }
  if (h.noise_variance > kMaxNoiseVariance) {
    fail("noise_variance " + std::to_string(h.noise_variance) + " above " +
         std::to_string(kMaxNoiseVariance) +
         ": a 5 mm marker swap would no longer stand out of the noise");
  }
  if (h.period_s < kMinPeriod_s || h.period_s > kMaxPeriod_s) {
    fail("period_s " + std::to_string(h.period_s) + " outside the breathing range [" +
         std::to_string(kMinPeriod_s) + ", " + std::to_string(kMaxPeriod_s) + "] s");
  }
  if (window_span_s < h.period_s) {
    fail("window (window_samples x min_spacing_s = " + std::to_string(window_span_s) +
         " s) shorter than one period_s " + std::to_string(h.period_s));
  }
}
}  // namespace

const char* gp_axis_name(int axis) {
  return axis >= 0 && axis < kGpOutputs ? kAxisNames[axis] : "?";
}

nlohmann::json to_payload(const GpParameterSet& set) {
  nlohmann::json axes = nlohmann::json::array();
  for (int i = 0; i < kGpOutputs; ++i) {
    const auto& h = set.axes[static_cast<std::size_t>(i)];
    axes.push_back({{"name", kAxisNames[i]},
                    {"fitted", set.fitted[static_cast<std::size_t>(i)]},
                    {"signal_variance", h.signal_variance},
                    {"length_scale_s", h.length_scale_s},
                    {"periodic_length_scale", h.periodic_length_scale},
                    {"period_s", h.period_s},
                    {"noise_variance", h.noise_variance},
                    {"lml", set.lml[static_cast<std::size_t>(i)]}});
  }
  nlohmann::json payload = {{"kernel", kKernel},
                            {"window_samples", set.window_samples},
                            {"min_spacing_s", set.min_spacing_s},
                            {"axes", axes},
                            {"source", set.source}};
  if (set.phase_clock.reference_period_s > 0.0) {
    payload["phase_clock"] = {{"reference_period_s", set.phase_clock.reference_period_s},
                              {"reference_axis", kAxisNames[set.phase_clock.reference_axis]},
                              {"min_hysteresis", set.phase_clock.min_hysteresis}};
  }
  return payload;
}

GpParameterSet from_payload(const nlohmann::json& payload) {
  const PayloadReader r(payload, "payload");
  GpParameterSet set;
  set.window_samples = r.integer("window_samples", kMinWindowSamples, kGpWindow);
  set.min_spacing_s = r.number("min_spacing_s", kMinSpacing_s, 10.0);
  const double window_span_s = set.window_samples * set.min_spacing_s;
  for (int i = 0; i < kGpOutputs; ++i) {
    const PayloadReader a = r.element("axes", static_cast<std::size_t>(i), kGpOutputs);
    if (a.text("name") != kAxisNames[i]) {
      throw ParamFileError(a.path() + ".name is '" + a.text("name") + "', expected '" +
                           kAxisNames[i] + "'");
    }
    gp::QuasiPeriodicHyperparameters& h = set.axes[static_cast<std::size_t>(i)];
    h.signal_variance = a.number("signal_variance", 1e-12, 1e8);
    h.length_scale_s = a.number("length_scale_s", 1e-3, 1e6);
    h.periodic_length_scale = a.number("periodic_length_scale", 1e-2, 1e3);
    h.period_s = a.number("period_s", 1e-2, 1e4);
    h.noise_variance = a.number("noise_variance", 1e-12, 1e8);
    const gp::HyperparameterError e = gp::validate(h);
    if (e != gp::HyperparameterError::kNone)
      throw ParamFileError(a.path() + ": " + gp::describe(e));
    check_plausible(a, h, window_span_s);
    set.fitted[static_cast<std::size_t>(i)] = a.boolean("fitted");
    set.lml[static_cast<std::size_t>(i)] = a.has("lml") ? a.number("lml", -1e300, 1e300) : 0.0;
  }
  if (r.has("phase_clock")) {
    const PayloadReader c = r.object("phase_clock");
    set.phase_clock.reference_period_s = c.number("reference_period_s", 0.5, 60.0);
    const std::string axis = c.text("reference_axis");
    set.phase_clock.reference_axis = -1;
    for (int i = 0; i < kGpOutputs; ++i)
      if (axis == kAxisNames[i]) set.phase_clock.reference_axis = i;
    if (set.phase_clock.reference_axis < 0)
      throw ParamFileError(c.path() + ".reference_axis '" + axis + "' is not an axis");
    set.phase_clock.min_hysteresis = c.number("min_hysteresis", 0.0, 1e3);
    if (gp::validate(set.phase_clock) != gp::PhaseClockConfigError::kNone)
      throw ParamFileError(c.path() + " is invalid");
  }
  if (payload.contains("source")) set.source = payload["source"];
  return set;
}

void write_gp_parameters(const std::string& path, const GpParameterSet& set) {
  write_param_file(path, kGpParameterFormat, kGpParameterVersion, to_payload(set));
}

GpParameterSet read_gp_parameters(const std::string& path) {
  const ParamDocument doc = read_param_file(path, kGpParameterFormat, 1, kGpParameterVersion);
  try {
    return from_payload(doc.payload);
  } catch (const ParamFileError& e) {
    throw ParamFileError(path + ": " + e.what());
  }
}

std::string gp_parameter_summary(const GpParameterSet& set) {
  std::ostringstream out;
  out << "GP parameters (" << kGpParameterFormat << " v" << kGpParameterVersion << ")\n"
      << "kernel: " << kKernel << "\n"
      << "window: " << set.window_samples << " samples, min spacing " << set.min_spacing_s * 1e3
      << " ms\n";
  if (set.phase_clock.reference_period_s > 0.0) {
    out << "phase clock: reference period " << set.phase_clock.reference_period_s
        << " s, driven by " << kAxisNames[set.phase_clock.reference_axis]
        << " (hysteresis >= " << set.phase_clock.min_hysteresis << ")\n";
  } else {
    out << "phase clock: off (GP input = tracker time)\n";
  }
  out << "\n";
  char line[256];
  std::snprintf(line, sizeof line, "%-7s %-6s %12s %10s %8s %8s %12s %12s\n", "axis", "fitted", "c",
                "l_s", "lp", "p_s", "sn2", "LML");
  out << line;
  for (int i = 0; i < kGpOutputs; ++i) {
    const auto& h = set.axes[static_cast<std::size_t>(i)];
    std::snprintf(line, sizeof line, "%-7s %-6s %12.5g %10.4g %8.4g %8.4f %12.5g %12.5g\n",
                  kAxisNames[i], set.fitted[static_cast<std::size_t>(i)] ? "yes" : "no",
                  h.signal_variance, h.length_scale_s, h.periodic_length_scale, h.period_s,
                  h.noise_variance, set.lml[static_cast<std::size_t>(i)]);
    out << line;
  }
  if (!set.source.empty()) out << "\nsource: " << set.source.dump() << "\n";
  return out.str();
}

gp::MotionPredictorConfig predictor_config(const GpParameterSet& set, const gp::TrackedPose& goal) {
  gp::MotionPredictorConfig config;
  config.axes = set.axes;
  config.window_samples = set.window_samples;
  config.min_spacing_s = set.min_spacing_s;
  config.phase_clock = set.phase_clock;
  config.goal = goal;
  config.autoregression.enabled = true;  // the product's predictor: GPs stacked with the ARs
  return config;
}

}  // namespace needle::codegen
