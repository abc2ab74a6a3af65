#include "hal/app/telemetry_log.hpp"

#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>

namespace needle::app {
namespace {

using control::Telemetry;

// One column: its name, how to read it out of a cycle and how to write it back.
struct Column {
  std::string name;
  std::function<double(const LoggedCycle&)> get;
  std::function<void(LoggedCycle&, double)> set;
};

template <typename Vec>
void add_vector(std::vector<Column>& c, const std::string& prefix, int n, Vec Telemetry::*member) {
  for (int i = 0; i < n; ++i) {
    c.push_back({prefix + std::to_string(i),
                 [=](const LoggedCycle& l) { return (l.telemetry.*member)(i); },
                 [=](LoggedCycle& l, double v) { (l.telemetry.*member)(i) = v; }});
  }
}

template <typename T>
void add_scalar(std::vector<Column>& c, const std::string& name, T Telemetry::*member) {
  c.push_back({name, [=](const LoggedCycle& l) { return static_cast<double>(l.telemetry.*member); },
               [=](LoggedCycle& l, double v) { l.telemetry.*member = static_cast<T>(v); }});
}

template <typename E>
void add_enum(std::vector<Column>& c, const std::string& name, E Telemetry::*member) {
  c.push_back({name,
               [=](const LoggedCycle& l) {
                 return static_cast<double>(static_cast<int>(l.telemetry.*member));
               },
               [=](LoggedCycle& l, double v) {
                 l.telemetry.*member = static_cast<E>(static_cast<int>(v));
               }});
}

const std::vector<Column>& columns() {
  static const std::vector<Column> all = [] {
    std::vector<Column> c;
    add_scalar(c, "cycle", &Telemetry::cycle);
    add_scalar(c, "t_s", &Telemetry::t_s);
    add_enum(c, "mode", &Telemetry::mode);
    add_enum(c, "reason", &Telemetry::reason);
    add_scalar(c, "path_index", &Telemetry::path_index);
    add_scalar(c, "reference_path_index", &Telemetry::reference_path_index);
    add_vector(c, "tip_m_", 3, &Telemetry::tip_position_m);
    for (int k = 0; k < 9; ++k) {
      c.push_back({"tip_R" + std::to_string(k),
                   [=](const LoggedCycle& l) { return l.telemetry.tip_rotation(k / 3, k % 3); },
                   [=](LoggedCycle& l, double v) { l.telemetry.tip_rotation(k / 3, k % 3) = v; }});
    }
    add_vector(c, "ref_m_", 3, &Telemetry::reference_position_m);
    add_scalar(c, "err_ref_m", &Telemetry::tip_error_vs_reference_m);
    add_scalar(c, "err_ref_rad", &Telemetry::tip_error_vs_reference_rad);
    add_scalar(c, "prediction_valid", &Telemetry::prediction_valid);
    add_scalar(c, "gp_ready", &Telemetry::gp_ready);
    add_scalar(c, "prediction_target_t_s", &Telemetry::prediction_target_t_s);
    add_vector(c, "gp150_", 6, &Telemetry::prediction_150ms);
    add_vector(c, "gp150_std_", 6, &Telemetry::prediction_150ms_std);
    add_vector(c, "gp150_band_sd_", 6, &Telemetry::prediction_150ms_band_sd);
    add_scalar(c, "new_sample", &Telemetry::new_sample);
    add_vector(c, "meas_", 6, &Telemetry::last_measurement);
    add_scalar(c, "joint_position_limit", &Telemetry::joint_position_limit);
    add_scalar(c, "joint_velocity_limit", &Telemetry::joint_velocity_limit);
    add_scalar(c, "torque_clipped", &Telemetry::torque_clipped);
    add_scalar(c, "drives_enabled", &Telemetry::drives_enabled);
    add_scalar(c, "mpc_iterations", &Telemetry::mpc_iterations);
    add_enum(c, "mpc_status", &Telemetry::mpc_status);
    add_enum(c, "clik_status", &Telemetry::clik_status);
    add_scalar(c, "max_abs_innovation", &Telemetry::max_abs_innovation);
    add_vector(c, "innovation_sd_scale_", 6, &Telemetry::innovation_sd_scale);
    add_vector(c, "q_rad_", 7, &Telemetry::q_rad);
    add_vector(c, "q_ref_rad_", 7, &Telemetry::q_ref_rad);
    add_vector(c, "tau_Nm_", 7, &Telemetry::torque_Nm);
    c.push_back({"compute_us", [](const LoggedCycle& l) { return l.compute_us; },
                 [](LoggedCycle& l, double v) { l.compute_us = v; }});
    c.push_back({"lateness_us", [](const LoggedCycle& l) { return l.lateness_us; },
                 [](LoggedCycle& l, double v) { l.lateness_us = v; }});
    c.push_back({"deadline_miss", [](const LoggedCycle& l) { return l.deadline_miss ? 1.0 : 0.0; },
                 [](LoggedCycle& l, double v) { l.deadline_miss = v != 0.0; }});
    return c;
  }();
  return all;
}

}  // namespace

TelemetryLogWriter::TelemetryLogWriter(const std::string& path) {
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) throw std::runtime_error(path + ": cannot open the cycle log for writing");
  std::setvbuf(file_, nullptr, _IOFBF, 1 << 20);
  std::fprintf(file_,
               "# needle_controller cycle log: one row per control cycle; SI units, base frame; "
               "mode/reason/status as enum values (firmware/control/supervisor.hpp)\n");
  bool first = true;
  for (const Column& c : columns()) {
    std::fprintf(file_, "%s%s", first ? "" : ",", c.name.c_str());
    first = false;
  }
  std::fputc('\n', file_);
}

TelemetryLogWriter::~TelemetryLogWriter() {
  if (file_) std::fclose(file_);
}

void TelemetryLogWriter::write(const LoggedCycle& cycle) {
  bool first = true;
  for (const Column& c : columns()) {
    std::fprintf(file_, first ? "%.17g" : ",%.17g", c.get(cycle));
    first = false;
  }
  std::fputc('\n', file_);
  ++rows_;
}

void TelemetryLogWriter::flush() { std::fflush(file_); }

bool read_telemetry_log(const std::string& path, std::vector<LoggedCycle>& cycles,
                        std::string& error) {
  std::ifstream in(path);
  if (!in) {
    error = path + ": cannot open";
    return false;
  }
  std::string line;
  int line_no = 0;
  std::vector<const Column*> order;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string cell;
    if (order.empty()) {
      while (std::getline(ss, cell, ',')) {
        const Column* found = nullptr;
        for (const Column& c : columns())
          if (c.name == cell) found = &c;
        if (!found) {
          error = path + ":" + std::to_string(line_no) + ": unknown column " + cell;
          return false;
        }
        order.push_back(found);
      }
      if (order.size() != columns().size()) {
        error = path + ": header has " + std::to_string(order.size()) + " of " +
                std::to_string(columns().size()) + " columns";
        return false;
      }
      continue;
    }
    LoggedCycle cycle;
    std::size_t i = 0;
    while (std::getline(ss, cell, ',')) {
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      if (i >= order.size() || end == cell.c_str() || *end != '\0') {
        error = path + ":" + std::to_string(line_no) + ": malformed row";
        return false;
      }
      order[i++]->set(cycle, v);
    }
    if (i != order.size()) {
      error = path + ":" + std::to_string(line_no) + ": " + std::to_string(i) + " of " +
              std::to_string(order.size()) + " cells";
      return false;
    }
    cycles.push_back(cycle);
  }
  if (order.empty()) {
    error = path + ": no header";
    return false;
  }
  return true;
}

}  // namespace needle::app
