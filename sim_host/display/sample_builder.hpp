#pragma once
// Turns the controller's telemetry of one cycle into a DisplaySample on the control thread:
// the same truth and depth figures the run recorder scores, computed without allocating.
#include <cstddef>
#include <vector>

#include "firmware/clik/clik_types.hpp"
#include "firmware/control/controller_io.hpp"
#include "firmware/control/telemetry.hpp"
#include "sim_host/display/display_sample.hpp"
#include "sim_host/sim/target_tracker_source.hpp"

namespace needle::display {

class SampleBuilder {
 public:
  // `path` must outlive the builder; insertion_start/end: path indices of the planned insertion.
  SampleBuilder(const std::vector<clik::PathSample>& path, const Eigen::Vector3d& goal_position_m,
                std::size_t insertion_start, std::size_t insertion_end);

  // truth may be null (no simulator): the truth figures stay zero.
  DisplaySample build(const control::Telemetry& tel, double truth_t_s,
                      const sim::TargetTrackerSource* truth, const control::BusHealth& bus) const;

 private:
  const std::vector<clik::PathSample>& path_;
  Eigen::Vector3d goal_position_m_;
  Eigen::Vector3d entry_m_;
  Eigen::Vector3d axis_;  // unit vector of the planned insertion
};

}  // namespace needle::display
