// plan_path: intervention file -> validated, checksummed path file for the firmware's CLIK.
// Exit status: 0 planned and written, 2 refused (reason on stderr), 1 usage or I/O error.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>

#include "codegen/path/path_file.hpp"
#include "codegen/path/path_planner.hpp"

int main(int argc, char** argv) {
  CLI::App app{"Plan the needle path (approach + straight insertion) and write the path file"};
  std::string intervention_file;
  std::string output_file;
  app.add_option("-i,--intervention", intervention_file,
                 "intervention JSON (see codegen/path/default_intervention.json)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("-o,--output", output_file, "path file to write (JSON, versioned, CRC-32)");
  CLI11_PARSE(app, argc, argv);

  needle::path::InterventionFile input;
  std::string error;
  if (!needle::path::read_intervention_file(intervention_file, input, error)) {
    std::fprintf(stderr, "plan_path: %s\n", error.c_str());
    return 1;
  }
  const needle::path::PlanResult plan = needle::path::plan_path(input.intervention, input.margins);
  if (!plan.ok()) {
    std::fprintf(stderr, "plan_path: refused (%s): %s\n", needle::path::plan_error_name(plan.error),
                 plan.reason.c_str());
    return 2;
  }
  const needle::path::PathReport& r = plan.path.report;
  std::printf(
      "planned %zu samples (%.3f s): approach %.3f s, feed %.3f s at %.4f mm/s, needle roll %.1f "
      "deg\n",
      plan.path.samples.size(), plan.path.samples.size() * plan.path.sample_period_s,
      r.approach_duration_s, r.insertion_duration_s, r.feed_speed_m_s * 1e3,
      r.needle_roll_rad * 180.0 / 3.14159265358979);
  std::printf("criterion %.3f (worst min(sigma/0.1, d_lim/0.5)), %d of %d branches feasible\n",
              r.criterion, r.feasible_candidates, r.candidates);
  std::printf(
      "min singular value %.4f at t = %.3f s; max |q|/q_max %.3f, |qd|/qd_max %.3f, |qdd|/qdd_max "
      "%.3f\n",
      r.min_singular_value, r.min_singular_value_time_s, r.max_position_ratio, r.max_velocity_ratio,
      r.max_acceleration_ratio);
  std::printf("feed accuracy: |fk(q_path) - planned| <= %.2e m, %.2e rad\n",
              r.max_insertion_position_error_m, r.max_insertion_orientation_error_rad);
  if (!output_file.empty()) {
    if (!needle::path::write_path_file(output_file, plan.path, input.margins, error)) {
      std::fprintf(stderr, "plan_path: %s\n", error.c_str());
      return 1;
    }
    std::printf("wrote %s\n", output_file.c_str());
  }
  return 0;
}
