// Fuzz target: codegen/gp's reader of the "needle.gp_parameters" payload (from_payload), the
// code between a parameter file and the firmware's GP configuration. The input is JSON: either a
// payload or a whole parameter file (then its payload is read, and the file itself through
// parse_param_document). A read either throws ParamFileError or returns a set that passes the
// firmware's own hyperparameter check and round-trips through to_payload.
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "codegen/gp/gp_parameter_file.hpp"
#include "codegen/param_file/param_file.hpp"
#include "firmware/gp/quasi_periodic_kernel.hpp"
#include "tests/fuzz/fuzz_check.hpp"
#include "tests/fuzz/fuzz_targets.hpp"

namespace needle::fuzz {
namespace {

using nlohmann::json;

bool same(const codegen::GpParameterSet& a, const codegen::GpParameterSet& b) {
  for (std::size_t i = 0; i < a.axes.size(); ++i) {
    const auto& x = a.axes[i];
    const auto& y = b.axes[i];
    if (x.signal_variance != y.signal_variance || x.length_scale_s != y.length_scale_s ||
        x.periodic_length_scale != y.periodic_length_scale || x.period_s != y.period_s ||
        x.noise_variance != y.noise_variance) {
      return false;
    }
  }
  return a.fitted == b.fitted && a.lml == b.lml && a.window_samples == b.window_samples &&
         a.min_spacing_s == b.min_spacing_s && a.source == b.source;
}

void check_set(const codegen::GpParameterSet& set) {
  NEEDLE_FUZZ_CHECK(set.window_samples >= 2 && set.window_samples <= kGpWindow);
  NEEDLE_FUZZ_CHECK(std::isfinite(set.min_spacing_s) && set.min_spacing_s >= 0.0 &&
                    set.min_spacing_s <= 10.0);
  for (std::size_t i = 0; i < set.axes.size(); ++i) {
    const auto& h = set.axes[i];
    NEEDLE_FUZZ_CHECK(gp::validate(h) == gp::HyperparameterError::kNone);
    NEEDLE_FUZZ_CHECK(h.signal_variance > 0.0 && h.length_scale_s > 0.0 &&
                      h.periodic_length_scale > 0.0 && h.period_s > 0.0 && h.noise_variance > 0.0);
    NEEDLE_FUZZ_CHECK(std::isfinite(set.lml[i]));
  }
}

}  // namespace

int gp_parameters(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const json input = json::parse(text, nullptr, false);
  if (input.is_discarded()) return 0;
  const bool whole_file =
      input.is_object() && input.contains("payload") && input.contains("format");
  if (whole_file) {
    try {
      const codegen::ParamDocument doc = codegen::parse_param_document(
          text, "fuzz.json", codegen::kGpParameterFormat, 1, codegen::kGpParameterVersion);
      NEEDLE_FUZZ_CHECK(doc.payload == input["payload"]);
    } catch (const codegen::ParamFileError&) {
    }
  }
  const json& payload = whole_file ? input["payload"] : input;

  codegen::GpParameterSet set;
  try {
    set = codegen::from_payload(payload);
  } catch (const codegen::ParamFileError&) {
    return 0;  // any other exception type escapes and counts as a crash
  }
  check_set(set);

  // What the writer makes of the set reads back to the same set, also through a sealed file.
  const json written = codegen::to_payload(set);
  const codegen::GpParameterSet back = codegen::from_payload(written);
  NEEDLE_FUZZ_CHECK(same(back, set));
  const json file = codegen::make_param_document(codegen::kGpParameterFormat,
                                                 codegen::kGpParameterVersion, written);
  const codegen::ParamDocument doc = codegen::parse_param_document(
      file.dump(2), "rewritten", codegen::kGpParameterFormat, 1, codegen::kGpParameterVersion);
  NEEDLE_FUZZ_CHECK(same(codegen::from_payload(doc.payload), set));

  NEEDLE_FUZZ_CHECK(!codegen::gp_parameter_summary(set).empty());
  const gp::MotionPredictorConfig config = codegen::predictor_config(set, gp::TrackedPose{});
  NEEDLE_FUZZ_CHECK(config.window_samples == set.window_samples);
  return 0;
}

}  // namespace needle::fuzz
