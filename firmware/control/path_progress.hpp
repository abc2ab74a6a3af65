#pragma once
// Where the controller is on the planned path, and the horizon's window of it. The supervisor
// decides each cycle whether path time advances, holds or runs backwards (retract); the window
// then shows the path as it will be followed: moving forward, at rest on the current sample, or
// backwards (velocities negated).
#include <cstddef>

#include "firmware/clik/clik_types.hpp"

namespace needle::control {

enum class PathMotion { kHold, kForward, kReverse };

class PathProgress {
 public:
  // samples must stay valid while in use; count >= 1.
  bool configure(const clik::PathSample* samples, std::size_t count);
  void restart() { index_ = 0; }

  // Moves the index by one sample (clamped to the path) and fills the window for that motion.
  void step(PathMotion motion, clik::PathWindow& window);

  std::size_t index() const { return index_; }
  std::size_t count() const { return count_; }
  const clik::PathSample& current() const { return samples_[index_]; }

 private:
  const clik::PathSample* samples_ = nullptr;
  std::size_t count_ = 0;
  std::size_t index_ = 0;
};

// The window of a path at rest on `sample` (velocities and accelerations zero).
void fill_held_window(const clik::PathSample& sample, clik::PathWindow& window);

}  // namespace needle::control
