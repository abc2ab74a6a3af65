#pragma once
// The controller's cycle log (CSV, one row per control cycle, every number at full precision so
// a scorer reproduces the in-process figures bit for bit): time, supervisor mode and reason,
// path indices, tip and reference pose, errors, the GP's 150 ms prediction, the tracker's last
// measurement, joint states, references and torques, solver status and cycle timing.
// TelemetryLogWriter writes it; read_telemetry_log reads it back (sim_host/runner/score_run).
#include <cstdio>
#include <string>
#include <vector>

#include "firmware/control/telemetry.hpp"

namespace needle::app {

struct LoggedCycle {
  control::Telemetry telemetry;
  double compute_us = 0.0;
  double lateness_us = 0.0;
  bool deadline_miss = false;
};

class TelemetryLogWriter {
 public:
  // Throws std::runtime_error if the file cannot be written.
  explicit TelemetryLogWriter(const std::string& path);
  ~TelemetryLogWriter();
  TelemetryLogWriter(const TelemetryLogWriter&) = delete;
  TelemetryLogWriter& operator=(const TelemetryLogWriter&) = delete;

  void write(const LoggedCycle& cycle);
  void flush();
  std::uint64_t rows() const { return rows_; }

 private:
  std::FILE* file_ = nullptr;
  std::uint64_t rows_ = 0;
};

// False with `error` naming the line on a malformed file.
bool read_telemetry_log(const std::string& path, std::vector<LoggedCycle>& cycles,
                        std::string& error);

}  // namespace needle::app
