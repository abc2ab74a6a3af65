#include "sim_host/sim/scenario.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "firmware/robot/joint_limits.hpp"
#include "firmware/robot/rotation.hpp"

namespace needle::sim {
namespace {

using nlohmann::json;
constexpr double kDeg = robot::kPi / 180.0;

// A JSON object whose keys are checked: get* mark keys as used, finish() rejects the rest.
class Section {
 public:
  Section(const json& j, std::string path, const std::string& source)
      : j_(j), path_(std::move(path)), source_(source) {
    if (!j_.is_object()) fail("", "expected an object");
  }
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw ScenarioError(source_ + ": " + name(key) + ": " + what);
  }
  std::string name(const std::string& key) const {
    if (key.empty()) return path_.empty() ? "(top level)" : path_;
    return path_.empty() ? key : path_ + "." + key;
  }
  bool has(const std::string& key) const { return j_.contains(key); }
  const json* find(const std::string& key) {
    used_.insert(key);
    const auto it = j_.find(key);
    return it == j_.end() ? nullptr : &*it;
  }
  double number(const std::string& key, double fallback, double lo, double hi) {
    const json* v = find(key);
    if (!v) return fallback;
    return check_number(*v, key, lo, hi);
  }
  double check_number(const json& v, const std::string& key, double lo, double hi) const {
    if (!v.is_number()) fail(key, std::string("expected a number, got ") + v.type_name());
    const double x = v.get<double>();
    if (!std::isfinite(x) || x < lo || x > hi) {
      std::ostringstream s;
      s << x << " is out of range [" << lo << ", " << hi << "]";
      fail(key, s.str());
    }
    return x;
  }
  std::uint64_t integer(const std::string& key, std::uint64_t fallback, std::uint64_t lo,
                        std::uint64_t hi) {
    const json* v = find(key);
    if (!v) return fallback;
    if (!v->is_number_integer() ||
        (v->is_number_integer() && !v->is_number_unsigned() && v->get<std::int64_t>() < 0)) {
      fail(key, std::string("expected a non-negative integer, got ") +
                    (v->is_number() ? "a negative or fractional number" : v->type_name()));
    }
    const std::uint64_t x = v->get<std::uint64_t>();
    if (x < lo || x > hi)
      fail(key, std::to_string(x) + " is out of range [" + std::to_string(lo) + ", " +
                    std::to_string(hi) + "]");
    return x;
  }
  bool boolean(const std::string& key, bool fallback) {
    const json* v = find(key);
    if (!v) return fallback;
    if (!v->is_boolean()) fail(key, std::string("expected true or false, got ") + v->type_name());
    return v->get<bool>();
  }
  std::string string(const std::string& key, const std::string& fallback) {
    const json* v = find(key);
    if (!v) return fallback;
    if (!v->is_string()) fail(key, std::string("expected a string, got ") + v->type_name());
    return v->get<std::string>();
  }
  std::string choice(const std::string& key, const std::string& fallback,
                     const std::vector<std::string>& options) {
    const std::string s = string(key, fallback);
    for (const std::string& o : options)
      if (s == o) return s;
    std::string list;
    for (const std::string& o : options) list += (list.empty() ? "" : ", ") + o;
    fail(key, "'" + s + "' is not one of " + list);
  }
  template <std::size_t N>
  std::array<double, N> numbers(const std::string& key, const std::array<double, N>& fallback,
                                double lo, double hi) {
    const json* v = find(key);
    if (!v) return fallback;
    if (!v->is_array() || v->size() != N)
      fail(key, "expected an array of " + std::to_string(N) + " numbers");
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i)
      out[i] = check_number((*v)[i], key + "[" + std::to_string(i) + "]", lo, hi);
    return out;
  }
  // A hex string ("0x181") or a number.
  std::uint32_t code(const std::string& key, std::uint32_t fallback, std::uint32_t hi) {
    const json* v = find(key);
    if (!v) return fallback;
    std::uint64_t x = 0;
    if (v->is_number_unsigned()) {
      x = v->get<std::uint64_t>();
    } else if (v->is_string()) {
      const std::string s = v->get<std::string>();
      std::size_t used = 0;
      try {
        x = std::stoull(s, &used, 0);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != s.size())
        fail(key, "'" + s + "' is not a number (write e.g. \"0x181\")");
    } else {
      fail(key,
           std::string("expected a hex string or a non-negative integer, got ") + v->type_name());
    }
    if (x > hi) fail(key, std::to_string(x) + " is above " + std::to_string(hi));
    return static_cast<std::uint32_t>(x);
  }
  Section section(const std::string& key) {
    const json* v = find(key);
    static const json kEmpty = json::object();
    return Section(v ? *v : kEmpty, name(key), source_);
  }
  void finish() const {
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      if (!used_.count(it.key())) fail(it.key(), "unknown key (misspelt?)");
    }
  }
  const std::string& source() const { return source_; }

 private:
  const json& j_;
  std::string path_;
  const std::string& source_;
  std::set<std::string> used_;
};

constexpr double kInf = std::numeric_limits<double>::infinity();

void read_plant(Section s, Scenario& out) {
  const std::string set =
      s.choice("parameter_set", "iiwa7", {"iiwa7", "iiwa7_lbr_stack", "med7_cad"});
  out.parameter_set = set == "iiwa7"      ? ParameterSet::kIiwa7
                      : set == "med7_cad" ? ParameterSet::kMed7Cad
                                          : ParameterSet::kIiwa7LbrStack;
  out.friction = s.boolean("friction", true);
  out.plant.integration_step_s =
      s.number("integration_step_s", out.plant.integration_step_s, 1e-5, 1e-3);
  out.plant.encoder_counts_per_rev = static_cast<std::uint32_t>(
      s.integer("encoder_counts_per_rev", out.plant.encoder_counts_per_rev, 16, 1u << 30));
  out.plant.velocity_from_encoder = s.boolean("velocity_from_encoder", false);
  out.plant.torque_sensor_noise_sd_Nm = s.number("torque_sensor_noise_sd_Nm", 0.0, 0.0, 10.0);
  out.initial_q_deg = s.numbers<kJoints>("initial_q_deg", out.initial_q_deg, -180.0, 180.0);
  for (std::size_t j = 0; j < kJoints;
       ++j) {  // each joint within its limit (firmware/robot/joint_limits.hpp)
    const double limit_deg = robot::lbr_med7::kPositionLimit_rad[j] / kDeg;
    if (std::fabs(out.initial_q_deg[j]) > limit_deg + 1e-9) {
      std::ostringstream what;
      what << out.initial_q_deg[j] << " deg is beyond the joint limit +-" << limit_deg << " deg";
      s.fail("initial_q_deg[" + std::to_string(j) + "]", what.str());
    }
  }
  s.finish();
}

void read_goal(Section s, Scenario& out) {
  const auto p = s.numbers<3>("position_m", {0.60, 0.05, 0.12}, -2.0, 2.0);
  const auto abc = s.numbers<3>("abc_deg", {0.0, 8.0, 180.0}, -360.0, 360.0);
  out.goal.position_m = Eigen::Vector3d(p[0], p[1], p[2]);
  out.goal.rotation =
      robot::rotation_from_euler_zyx_abc(Eigen::Vector3d(abc[0], abc[1], abc[2]) * kDeg);
  s.finish();
}

void read_motion(Section s, Scenario& out, const std::string& base_dir) {
  const std::string source = s.choice("source", "breathing", {"breathing", "trace"});
  BreathingConfig& b = out.breathing;
  if (source == "trace") {
    out.motion = MotionSource::kTrace;
    out.trace_file = s.string("trace_file", "");
    if (out.trace_file.empty()) s.fail("trace_file", "required when source is \"trace\"");
    if (out.trace_file[0] != '/') out.trace_file = base_dir + "/" + out.trace_file;
    out.trace_subtract_first = s.boolean("subtract_first_sample", true);
    s.finish();
    return;
  }
  out.motion = MotionSource::kBreathing;
  b.period_s = s.number("period_s", b.period_s, 0.5, 30.0);
  b.period_variation = s.number("period_variation", b.period_variation, 0.0, 0.3);
  b.amplitude_variation = s.number("amplitude_variation", b.amplitude_variation, 0.0, 0.3);
  b.variation_time_scale_s = s.number("variation_time_scale_s", b.variation_time_scale_s, 0.1, 1e4);
  b.variation_model =
      s.choice("variation_model", "gaussian", {"gaussian", "ornstein_uhlenbeck"}) == "gaussian"
          ? VariationModel::kGaussianSmoothed
          : VariationModel::kOrnsteinUhlenbeck;
  b.lujan_exponent_n = static_cast<int>(s.integer("lujan_exponent_n", 2, 1, 5));
  b.amplitude_mm = s.numbers<3>("amplitude_mm", {10.0, 2.0, 3.0}, -50.0, 50.0);
  b.phase_rad = s.numbers<3>("phase_rad", b.phase_rad, -10.0, 10.0);
  b.drift_mm_per_min = s.number("drift_mm_per_min", 0.0, -10.0, 10.0);
  b.angle_amplitude_deg = s.numbers<3>("angle_amplitude_deg", {0.1, 0.5, 0.1}, -10.0, 10.0);
  s.finish();
}

void read_tracker(Section s, Scenario& out) {
  TrackerMeasurementConfig& t = out.tracker;
  t.rate_hz = s.number("rate_hz", 60.0, 1.0, 1000.0);
  t.latency_s = s.number("latency_s", 0.015, 0.0, 1.0);
  t.noise_sd_m = s.number("noise_sd_mm", 0.1, 0.0, 10.0) * 1e-3;
  t.angle_noise_sd_rad = s.number("angle_noise_sd_deg", 0.01, 0.0, 5.0) * kDeg;
  t.dropout_probability = s.number("dropout_probability", 0.03, 0.0, 0.99);
  t.fit_rms_m = s.number("fit_rms_mm", 0.1, 0.0, 2.5) * 1e-3;
  t.occlusions.clear();
  if (const json* list = s.find("occlusions")) {
    if (!list->is_array()) s.fail("occlusions", "expected an array of {start_s, duration_s}");
    for (std::size_t i = 0; i < list->size(); ++i) {
      Section o((*list)[i], s.name("occlusions") + "[" + std::to_string(i) + "]", s.source());
      OcclusionWindow w;
      if (!o.has("start_s") || !o.has("duration_s")) o.fail("", "needs start_s and duration_s");
      w.start_s = o.number("start_s", 0.0, 0.0, 1e6);
      w.duration_s = o.number("duration_s", 0.0, 1e-3, 1e4);
      o.finish();
      t.occlusions.push_back(w);
    }
  }
  t.faults.clear();
  if (const json* list = s.find("faults")) {
    if (!list->is_array()) s.fail("faults", "expected an array of tracker faults");
    for (std::size_t i = 0; i < list->size(); ++i) {
      Section f((*list)[i], s.name("faults") + "[" + std::to_string(i) + "]", s.source());
      const std::string kind =
          f.choice("kind", "", {"outlier", "offset", "frozen", "time_backwards", "cough"});
      TrackerFault tf;
      tf.kind = kind == "outlier"          ? TrackerFault::Kind::kOutlier
                : kind == "offset"         ? TrackerFault::Kind::kOffset
                : kind == "frozen"         ? TrackerFault::Kind::kFrozen
                : kind == "time_backwards" ? TrackerFault::Kind::kTimeBackwards
                                           : TrackerFault::Kind::kCough;
      if (!f.has("start_s") || !f.has("duration_s")) f.fail("", "needs start_s and duration_s");
      tf.start_s = f.number("start_s", 0.0, 0.0, 1e6);
      tf.duration_s = f.number("duration_s", 1.0, 1e-3, 1e6);
      // Only the keys of this kind are read: another kind's key is an error (unknown key).
      if (kind == "outlier" || kind == "offset" || kind == "cough")
        tf.magnitude_mm = f.number("magnitude_mm", 5.0, 0.0, 1000.0);
      if (kind == "outlier") tf.probability = f.number("probability", 1.0, 0.0, 1.0);
      if (kind == "offset" || kind == "cough") {
        tf.direction = f.numbers<3>("direction", tf.direction, -1e3, 1e3);
        const double n2 = tf.direction[0] * tf.direction[0] + tf.direction[1] * tf.direction[1] +
                          tf.direction[2] * tf.direction[2];
        if (!(n2 > 0.0)) f.fail("direction", "must not be the zero vector");
      }
      if (kind == "time_backwards") tf.time_step_s = f.number("time_step_s", 0.5, 1e-6, 3600.0);
      if (kind == "cough") {
        tf.rise_s = f.number("rise_s", 0.3, 1e-3, 10.0);
        if (tf.rise_s > tf.duration_s) f.fail("rise_s", "must not be above duration_s");
      }
      f.finish();
      t.faults.push_back(tf);
    }
  }
  s.finish();
}

void read_faults(const json& list, const std::string& name, const std::string& source,
                 Scenario& out) {
  if (!list.is_array()) throw ScenarioError(source + ": " + name + ": expected an array");
  for (std::size_t i = 0; i < list.size(); ++i) {
    Section f(list[i], name + "[" + std::to_string(i) + "]", source);
    const std::string kind = f.choice("kind", "",
                                      {"drop", "delay", "corrupt", "duplicate", "drive_fault",
                                       "emcy", "silence_node", "bus_off", "spoof_feedback"});
    if (kind == "drive_fault" || kind == "emcy" || kind == "silence_node" || kind == "bus_off" ||
        kind == "spoof_feedback") {
      TimedFault t;
      t.kind = kind == "drive_fault"      ? TimedFault::Kind::kDriveFault
               : kind == "emcy"           ? TimedFault::Kind::kEmcy
               : kind == "bus_off"        ? TimedFault::Kind::kBusOff
               : kind == "spoof_feedback" ? TimedFault::Kind::kSpoofFeedback
                                          : TimedFault::Kind::kSilenceNode;
      t.at_s = f.number("at_s", 0.0, 0.0, 1e6);
      if (t.kind != TimedFault::Kind::kBusOff)
        t.node = static_cast<std::uint8_t>(f.integer("node", 1, 1, 127));
      if ((t.kind == TimedFault::Kind::kDriveFault || t.kind == TimedFault::Kind::kSpoofFeedback) &&
          t.node > kJoints)
        f.fail("node", kind + " needs a drive node 1..7");
      if (t.kind == TimedFault::Kind::kSpoofFeedback)
        t.offset_rad = f.number("offset_rad", 0.01, -1.0, 1.0);
      if (t.kind == TimedFault::Kind::kDriveFault || t.kind == TimedFault::Kind::kEmcy) {
        t.emcy_code = static_cast<std::uint16_t>(f.code("emcy_code", 0x1000, 0xFFFF));
      }
      if (t.kind == TimedFault::Kind::kSilenceNode || t.kind == TimedFault::Kind::kBusOff ||
          t.kind == TimedFault::Kind::kSpoofFeedback) {
        t.until_s = f.number("until_s", -1.0, -1.0, 1e6);
        if (t.until_s >= 0.0 && t.until_s <= t.at_s) f.fail("until_s", "must be after at_s");
      }
      f.finish();
      out.timed_faults.push_back(t);
      continue;
    }
    FrameFault r;
    r.action = kind == "drop"      ? FaultAction::kDrop
               : kind == "delay"   ? FaultAction::kDelay
               : kind == "corrupt" ? FaultAction::kCorrupt
                                   : FaultAction::kDuplicate;
    const std::string dir = f.choice("direction", "both", {"send", "receive", "both"});
    r.direction = dir == "send"      ? FaultDirection::kSend
                  : dir == "receive" ? FaultDirection::kReceive
                                     : FaultDirection::kBoth;
    r.id = f.code("id", 0, 0x7FF);
    r.mask = f.code("mask", f.has("id") ? 0x7FF : 0, 0x7FF);
    r.probability = f.number("probability", 1.0, 0.0, 1.0);
    r.start_s = f.number("start_s", 0.0, 0.0, 1e6);
    r.end_s = f.number("end_s", kInf, 0.0, kInf);
    if (f.has("end_s") && r.end_s <= r.start_s) f.fail("end_s", "must be after start_s");
    r.max_count = static_cast<std::int64_t>(f.integer("max_count", 0, 0, 1u << 31)) -
                  (f.has("max_count") ? 0 : 1);
    if (r.action == FaultAction::kDelay) {
      if (!f.has("delay_s")) f.fail("delay_s", "required for a delay");
      r.delay_s = f.number("delay_s", 0.0, 1e-6, 10.0);
    }
    if (r.action == FaultAction::kCorrupt) {
      r.corrupt_byte = static_cast<std::uint8_t>(f.integer("byte", 0, 0, 7));
      r.corrupt_xor = static_cast<std::uint8_t>(f.code("xor", 0x01, 0xFF));
      if (r.corrupt_xor == 0) f.fail("xor", "must flip at least one bit");
    }
    f.finish();
    out.frame_faults.push_back(r);
  }
}

}  // namespace

const robot::DynamicsParameters& parameters_of(ParameterSet set) {
  switch (set) {
    case ParameterSet::kIiwa7:
      return robot::iiwa7_parameters();
    case ParameterSet::kIiwa7LbrStack:
      return robot::iiwa7_lbr_stack_parameters();
    case ParameterSet::kMed7Cad:
      return robot::med7_cad_parameters();
  }
  return robot::iiwa7_parameters();
}

Scenario parse_scenario(const std::string& json_text, const std::string& source_name,
                        const std::string& base_dir) {
  json j;
  try {
    j = json::parse(json_text);
  } catch (
      const json::exception& e) {  // parse_error, and out_of_range for a number overflow ("1e400")
    throw ScenarioError(source_name + ": not valid JSON: " + e.what());
  }
  Scenario out;
  out.source = source_name;
  Section top(j, "", source_name);
  if (top.string("format", "") != "needle-sim-scenario")
    top.fail("format", "must be \"needle-sim-scenario\"");
  if (top.integer("version", 0, 0, 1000) != 1) top.fail("version", "only version 1 is understood");
  out.comment = top.string("comment", "");
  out.duration_s = top.number("duration_s", 180.0, 1.0, 1e5);
  out.seed = top.integer("seed", 1, 0, std::numeric_limits<std::uint64_t>::max());
  out.sync_period_s = top.number("sync_period_s", kSamplePeriod_s, 1e-4, 0.1);
  // The plant advances one SYNC period per SYNC while the controller integrates Ts per cycle, and
  // the drives expect SYNC every Ts: another period would silently run the two on different clocks.
  if (std::fabs(out.sync_period_s - kSamplePeriod_s) > 1e-12 * kSamplePeriod_s) {
    std::ostringstream what;
    what << out.sync_period_s
         << " s differs from the controller's Ts, kSamplePeriod_s = " << kSamplePeriod_s
         << " s (firmware/common/dimensions.hpp)";
    top.fail("sync_period_s", what.str());
  }
  out.sync_period_s = kSamplePeriod_s;
  read_plant(top.section("plant"), out);
  read_goal(top.section("goal"), out);
  read_motion(top.section("motion"), out, base_dir);
  read_tracker(top.section("tracker"), out);
  if (const json* faults = top.find("faults")) read_faults(*faults, "faults", source_name, out);
  top.finish();
  out.plant.seed = out.seed * 2 + 1;  // independent streams for plant noise and tracker
  out.tracker.seed = out.seed * 2 + 2;
  out.breathing.seed = out.seed;
  return out;
}

Scenario load_scenario(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ScenarioError(path + ": cannot open the scenario file");
  std::stringstream text;
  text << in.rdbuf();
  const auto slash = path.find_last_of('/');
  return parse_scenario(text.str(), path, slash == std::string::npos ? "." : path.substr(0, slash));
}

codegen::Trace scenario_motion(const Scenario& scenario) {
  if (scenario.motion == MotionSource::kBreathing) {
    try {
      return synthetic_relative_motion(scenario.breathing, scenario.duration_s + 10.0);
    } catch (const std::invalid_argument& e) {
      throw ScenarioError(scenario.source + ": motion: " + e.what());
    }
  }
  codegen::Trace trace;
  try {
    trace = codegen::read_trace(scenario.trace_file);
  } catch (const std::exception& e) {
    throw ScenarioError(scenario.source + ": motion.trace_file: " + e.what());
  }
  if (trace.size() == 0)
    throw ScenarioError(scenario.source + ": motion.trace_file: " + scenario.trace_file +
                        " has no rows");
  if (scenario.trace_subtract_first) {
    const auto p0 = trace.position_mm.front();
    const auto a0 = trace.has_angles ? trace.abc_deg.front() : std::array<double, 3>{};
    const Eigen::Matrix3d r0 =
        robot::rotation_from_euler_zyx_abc(Eigen::Vector3d(a0[0], a0[1], a0[2]) * kDeg);
    for (std::size_t i = 0; i < trace.size(); ++i) {
      for (std::size_t a = 0; a < 3; ++a) trace.position_mm[i][a] -= p0[a];
      if (trace.has_angles) {
        const auto& a = trace.abc_deg[i];
        const Eigen::Matrix3d r =
            robot::rotation_from_euler_zyx_abc(Eigen::Vector3d(a[0], a[1], a[2]) * kDeg);
        const Eigen::Vector3d rel =
            robot::euler_zyx_abc_rad(r * r0.transpose()) / kDeg;  // R_rel = R R_0^T
        trace.abc_deg[i] = {rel.x(), rel.y(), rel.z()};
      }
    }
  }
  return trace;
}

}  // namespace needle::sim
