#include "hal/robot/buffered_io.hpp"

namespace needle::hal {

bool BufferedIo::push_tracker_sample(const control::TrackerMeasurement& sample) {
  if (size_ == kTrackerCapacity) {
    ++overflows_;
    return false;
  }
  tracker_[static_cast<std::size_t>((head_ + size_) % kTrackerCapacity)] = sample;
  ++size_;
  return true;
}

bool BufferedIo::read_joints(control::JointMeasurements& out) {
  out = joints_;
  return joints_available_;
}

bool BufferedIo::next_tracker_sample(control::TrackerMeasurement& out) {
  if (size_ == 0) return false;
  out = tracker_[static_cast<std::size_t>(head_)];
  head_ = (head_ + 1) % kTrackerCapacity;
  --size_;
  return true;
}

}  // namespace needle::hal
