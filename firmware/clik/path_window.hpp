#pragma once
// Slicing a loaded path (kSamplePeriod_s apart) into the horizon's window.
#include <cstddef>

#include "firmware/clik/clik_types.hpp"
#include "firmware/robot/pose.hpp"

namespace needle::clik {

// window[k] = samples[start + k]. Past the last sample the path holds: the last pose with zero
// velocity and acceleration (the planned path ends at rest). Returns false (window untouched)
// when there are no samples or start is beyond the end.
bool fill_path_window(const PathSample* samples, std::size_t count, std::size_t start,
                      PathWindow& window);

// The path sample that holds the tool at its pose at q, at rest (a dwell, or a test's hold).
PathSample held_path_sample(const robot::JointVector& q, const robot::Pose& flange_to_tool);

}  // namespace needle::clik
