#include "codegen/path/path_file.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "codegen/param_file/param_file.hpp"
#include "firmware/robot/rotation.hpp"

namespace needle::path {

namespace {
using nlohmann::json;
constexpr double kDeg = robot::kPi / 180.0;

template <int N>
bool read_vector(const json& j, const char* key, Eigen::Matrix<double, N, 1>& out,
                 std::string& error) {
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != N) {
    error = std::string("'") + key + "' must be an array of " + std::to_string(N) + " numbers";
    return false;
  }
  for (int i = 0; i < N; ++i) {
    if (!j[key][i].is_number()) {
      error = std::string("'") + key + "' has a non-number entry";
      return false;
    }
    out(i) = j[key][i].get<double>();
  }
  if (!out.allFinite()) {
    error = std::string("'") + key + "' is not finite";
    return false;
  }
  return true;
}

bool read_number(const json& j, const char* key, double& out, std::string& error,
                 bool optional = false) {
  if (!j.contains(key)) {
    if (optional) return true;
    error = std::string("missing '") + key + "'";
    return false;
  }
  if (!j[key].is_number() || !std::isfinite(j[key].get<double>())) {
    error = std::string("'") + key + "' must be a finite number";
    return false;
  }
  out = j[key].get<double>();
  return true;
}

template <typename Derived>
json to_array(const Eigen::MatrixBase<Derived>& v) {
  json a = json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

json quaternion_wxyz(const Eigen::Matrix3d& r) {
  const Eigen::Quaterniond q(r);
  return json::array({q.w(), q.x(), q.y(), q.z()});
}

bool rotation_from_quaternion(const json& j, Eigen::Matrix3d& r) {
  if (!j.is_array() || j.size() != 4) return false;
  for (const auto& x : j)
    if (!x.is_number()) return false;
  Eigen::Quaterniond q(j[0].get<double>(), j[1].get<double>(), j[2].get<double>(),
                       j[3].get<double>());
  if (!std::isfinite(q.norm()) || std::abs(q.norm() - 1.0) > 1e-9) return false;
  r = q.normalized().toRotationMatrix();
  return true;
}

bool read_text(const std::string& file_name, std::string& text, std::string& error) {
  std::ifstream in(file_name, std::ios::binary);
  if (!in) {
    error = "cannot open '" + file_name + "'";
    return false;
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  text = buffer.str();
  return true;
}
}  // namespace

bool parse_intervention(const json& d, InterventionFile& out, std::string& error) {
  if (!d.is_object() || d.value("format", "") != "needle-intervention") {
    error = "not a needle-intervention file ('format')";
    return false;
  }
  if (!d.contains("version") || !d["version"].is_number_integer() ||
      d["version"].get<int>() != kInterventionFileVersion) {
    error = "unsupported intervention file version (expected " +
            std::to_string(kInterventionFileVersion) + ")";
    return false;
  }
  Intervention& in = out.intervention;
  robot::JointVector home_deg;
  if (!read_vector<3>(d, "goal_tip_position_m", in.goal_tip_position_m, error)) return false;
  if (!read_vector<3>(d, "needle_axis", in.needle_axis, error)) return false;
  if (!read_number(d, "insertion_depth_m", in.insertion_depth_m, error)) return false;
  if (!read_number(d, "insertion_speed_m_s", in.insertion_speed_m_s, error)) return false;
  if (!read_number(d, "speed_ramp_s", in.speed_ramp_s, error)) return false;
  if (!read_number(d, "approach_duration_s", in.approach_duration_s, error)) return false;
  if (!read_number(d, "dwell_at_entry_s", in.dwell_at_entry_s, error)) return false;
  if (!read_number(d, "dwell_at_goal_s", in.dwell_at_goal_s, error)) return false;
  if (!read_vector<7>(d, "home_q_deg", home_deg, error)) return false;
  in.home_q_rad = home_deg * kDeg;
  if (!d.contains("flange_to_tip") || !d["flange_to_tip"].is_object()) {
    error = "missing object 'flange_to_tip'";
    return false;
  }
  Eigen::Vector3d abc_deg;
  if (!read_vector<3>(d["flange_to_tip"], "position_m", in.flange_to_tip.position_m, error))
    return false;
  if (!read_vector<3>(d["flange_to_tip"], "rotation_abc_deg", abc_deg, error)) return false;
  in.flange_to_tip.rotation = robot::rotation_from_euler_zyx_abc(abc_deg * kDeg);
  in.needle_roll_rad.reset();
  if (d.contains("needle_roll_deg") && !d["needle_roll_deg"].is_null()) {
    double roll_deg = 0.0;
    if (!read_number(d, "needle_roll_deg", roll_deg, error)) return false;
    in.needle_roll_rad = roll_deg * kDeg;
  }
  if (d.contains("margins")) {
    const json& m = d["margins"];
    double margin_deg = out.margins.position_margin_rad / kDeg;
    if (!read_number(m, "position_margin_deg", margin_deg, error, true)) return false;
    out.margins.position_margin_rad = margin_deg * kDeg;
    if (!read_number(m, "velocity_fraction", out.margins.velocity_fraction, error, true))
      return false;
    if (!read_number(m, "acceleration_fraction", out.margins.acceleration_fraction, error, true))
      return false;
    if (!read_number(m, "min_singular_value", out.margins.min_singular_value, error, true))
      return false;
  }
  return true;
}

bool read_intervention_file(const std::string& file_name, InterventionFile& out,
                            std::string& error) {
  std::string text;
  if (!read_text(file_name, text, error)) return false;
  const json d = json::parse(text, nullptr, false);
  if (d.is_discarded()) {
    error = "'" + file_name + "' is not valid JSON";
    return false;
  }
  if (!parse_intervention(d, out, error)) {
    error = file_name + ": " + error;
    return false;
  }
  return true;
}

json path_to_json(const PlannedPath& path, const PlannerMargins& margins) {
  json samples;
  json phase = json::array(), q = json::array(), qd = json::array(), qdd = json::array(),
       position = json::array(), rotation = json::array(), velocity = json::array(),
       angular = json::array();
  for (std::size_t i = 0; i < path.samples.size(); ++i) {
    const clik::PathSample& s = path.samples[i];
    phase.push_back(static_cast<int>(path.phases[i]));
    q.push_back(to_array(s.q_rad));
    qd.push_back(to_array(s.qd_rad_s));
    qdd.push_back(to_array(s.qdd_rad_s2));
    position.push_back(to_array(s.tool_position_m));
    rotation.push_back(quaternion_wxyz(s.tool_rotation));
    velocity.push_back(to_array(s.tool_velocity_m_s));
    angular.push_back(to_array(s.tool_angular_velocity_rad_s));
  }
  samples["count"] = path.samples.size();
  samples["phase"] = phase;
  samples["q_rad"] = q;
  samples["qd_rad_s"] = qd;
  samples["qdd_rad_s2"] = qdd;
  samples["tool_position_m"] = position;
  samples["tool_quaternion_wxyz"] = rotation;
  samples["tool_velocity_m_s"] = velocity;
  samples["tool_angular_velocity_rad_s"] = angular;

  const PathReport& r = path.report;
  json payload;
  payload["joints"] = kJoints;
  payload["sample_period_s"] = path.sample_period_s;
  payload["goal_position_m"] = to_array(path.goal_position_m);
  payload["entry_position_m"] = to_array(path.entry_position_m);
  payload["needle_axis"] = to_array(path.needle_axis);
  payload["flange_to_tip"] = {{"position_m", to_array(path.flange_to_tip.position_m)},
                              {"quaternion_wxyz", quaternion_wxyz(path.flange_to_tip.rotation)}};
  payload["margins"] = {{"position_margin_rad", margins.position_margin_rad},
                        {"velocity_fraction", margins.velocity_fraction},
                        {"acceleration_fraction", margins.acceleration_fraction},
                        {"min_singular_value", margins.min_singular_value}};
  payload["report"] = {
      {"min_singular_value", r.min_singular_value},
      {"min_singular_value_time_s", r.min_singular_value_time_s},
      {"max_position_ratio", r.max_position_ratio},
      {"max_velocity_ratio", r.max_velocity_ratio},
      {"max_acceleration_ratio", r.max_acceleration_ratio},
      {"max_insertion_position_error_m", r.max_insertion_position_error_m},
      {"max_insertion_orientation_error_rad", r.max_insertion_orientation_error_rad},
      {"criterion", r.criterion},
      {"needle_roll_rad", r.needle_roll_rad},
      {"feed_speed_m_s", r.feed_speed_m_s},
      {"approach_duration_s", r.approach_duration_s},
      {"insertion_duration_s", r.insertion_duration_s},
      {"candidates", r.candidates},
      {"feasible_candidates", r.feasible_candidates}};
  payload["samples"] = samples;

  return codegen::make_param_document(kPathFileFormat, kPathFileVersion, payload);
}

bool write_path_file(const std::string& file_name, const PlannedPath& path,
                     const PlannerMargins& margins, std::string& error) {
  std::ofstream out(file_name, std::ios::binary | std::ios::trunc);
  if (!out) {
    error = "cannot write '" + file_name + "'";
    return false;
  }
  out << path_to_json(path, margins).dump() << '\n';
  if (!out) {
    error = "write to '" + file_name + "' failed";
    return false;
  }
  return true;
}

namespace {

// Sample period, goal, entry, needle axis and the flange-to-tip transform.
bool read_path_geometry(const json& p, PlannedPath& loaded, std::string& error) {
  if (!read_number(p, "sample_period_s", loaded.sample_period_s, error)) return false;
  if (!read_vector<3>(p, "goal_position_m", loaded.goal_position_m, error)) return false;
  if (!read_vector<3>(p, "entry_position_m", loaded.entry_position_m, error)) return false;
  if (!read_vector<3>(p, "needle_axis", loaded.needle_axis, error)) return false;
  if (!p.contains("flange_to_tip") ||
      !read_vector<3>(p["flange_to_tip"], "position_m", loaded.flange_to_tip.position_m, error) ||
      !p["flange_to_tip"].contains("quaternion_wxyz") ||
      !rotation_from_quaternion(p["flange_to_tip"]["quaternion_wxyz"],
                                loaded.flange_to_tip.rotation)) {
    if (error.empty()) error = "invalid flange_to_tip";
    return false;
  }
  return true;
}

bool read_path_margins(const json& p, PlannerMargins& margins, std::string& error) {
  if (!p.contains("margins")) {
    error = "missing margins";
    return false;
  }
  return read_number(p["margins"], "position_margin_rad", margins.position_margin_rad, error) &&
         read_number(p["margins"], "velocity_fraction", margins.velocity_fraction, error) &&
         read_number(p["margins"], "acceleration_fraction", margins.acceleration_fraction, error) &&
         read_number(p["margins"], "min_singular_value", margins.min_singular_value, error);
}

// Sample i of the column arrays in `s` (their lengths checked).
bool read_path_sample(const json& s, std::size_t i, clik::PathSample& x, Phase& phase_out,
                      std::string& error) {
  const json row = {{"q", s["q_rad"][i]},
                    {"qd", s["qd_rad_s"][i]},
                    {"qdd", s["qdd_rad_s2"][i]},
                    {"p", s["tool_position_m"][i]},
                    {"v", s["tool_velocity_m_s"][i]},
                    {"w", s["tool_angular_velocity_rad_s"][i]}};
  if (!read_vector<7>(row, "q", x.q_rad, error) || !read_vector<7>(row, "qd", x.qd_rad_s, error) ||
      !read_vector<7>(row, "qdd", x.qdd_rad_s2, error) ||
      !read_vector<3>(row, "p", x.tool_position_m, error) ||
      !read_vector<3>(row, "v", x.tool_velocity_m_s, error) ||
      !read_vector<3>(row, "w", x.tool_angular_velocity_rad_s, error) ||
      !rotation_from_quaternion(s["tool_quaternion_wxyz"][i], x.tool_rotation) ||
      !s["phase"][i].is_number_integer()) {
    error = "sample " + std::to_string(i) + ": " +
            (error.empty() ? "invalid rotation or phase" : error);
    return false;
  }
  const int phase = s["phase"][i].get<int>();
  if (phase < 0 || phase > 3) {
    error = "sample " + std::to_string(i) + ": unknown phase";
    return false;
  }
  phase_out = static_cast<Phase>(phase);
  return true;
}

// The samples: one array per column, every one `count` long.
bool read_path_samples(const json& p, PlannedPath& loaded, std::string& error) {
  const json& s = p.value("samples", json::object());
  const std::size_t count = s.value("count", std::size_t{0});
  const char* keys[] = {"phase",
                        "q_rad",
                        "qd_rad_s",
                        "qdd_rad_s2",
                        "tool_position_m",
                        "tool_quaternion_wxyz",
                        "tool_velocity_m_s",
                        "tool_angular_velocity_rad_s"};
  for (const char* key : keys) {
    if (!s.contains(key) || !s[key].is_array() || s[key].size() != count) {
      error = std::string("samples.") + key + " missing or not " + std::to_string(count) + " long";
      return false;
    }
  }
  loaded.samples.resize(count);
  loaded.phases.resize(count);
  for (std::size_t i = 0; i < count; ++i)
    if (!read_path_sample(s, i, loaded.samples[i], loaded.phases[i], error)) return false;
  return true;
}

}  // namespace

bool path_from_json(const json& d, PlannedPath& path, PlannerMargins& margins, std::string& error) {
  json p;
  try {
    p = codegen::parse_param_document(d.dump(), "path file", kPathFileFormat, kPathFileVersion,
                                      kPathFileVersion)
            .payload;
  } catch (const codegen::ParamFileError& e) {
    error = e.what();
    return false;
  }
  if (!p.contains("joints") || p["joints"] != kJoints) {
    error = "joint count differs from the firmware's";
    return false;
  }
  PlannedPath loaded;
  if (!read_path_geometry(p, loaded, error) || !read_path_margins(p, margins, error) ||
      !read_path_samples(p, loaded, error))
    return false;
  std::string reason;
  const PlanError check = validate_path(loaded, margins, loaded.report, reason);
  if (check != PlanError::kNone) {
    error = std::string("path fails validation (") + plan_error_name(check) + "): " + reason;
    return false;
  }
  path = std::move(loaded);
  return true;
}

bool read_path_file(const std::string& file_name, PlannedPath& path, PlannerMargins& margins,
                    std::string& error) {
  std::string text;
  if (!read_text(file_name, text, error)) return false;
  const json d = json::parse(text, nullptr, false);
  if (d.is_discarded()) {
    error = "'" + file_name + "' is not valid JSON";
    return false;
  }
  if (!path_from_json(d, path, margins, error)) {
    error = file_name + ": " + error;
    return false;
  }
  return true;
}

}  // namespace needle::path
