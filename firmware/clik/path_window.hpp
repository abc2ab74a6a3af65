#pragma once
// Slicing a loaded path (kSamplePeriod_s apart) into the horizon's window.
#include <cstddef>

#include "firmware/clik/clik_types.hpp"

namespace needle::clik {

// window[k] = samples[start + k]. Past the last sample the path holds: the last pose with zero
// velocity and acceleration (the planned path ends at rest). Returns false (window untouched)
// when there are no samples or start is beyond the end.
bool fill_path_window(const PathSample* samples, std::size_t count, std::size_t start,
                      PathWindow& window);

}  // namespace needle::clik
