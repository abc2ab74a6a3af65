#include "sim_host/display/frame_stream.hpp"

#include <utility>

namespace needle::display {

void FrameStream::publish(std::string frame) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    frame_ = std::move(frame);
    ++seq_;
  }
  changed_.notify_all();
}

FrameStream::Wait FrameStream::next(std::uint64_t& seq, std::string& frame, std::uint64_t& skipped,
                                    std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (!changed_.wait_for(lock, timeout, [&] { return closed_ || seq_ > seq; }))
    return Wait::kTimeout;
  if (closed_) return Wait::kClosed;
  if (seq != 0) skipped += seq_ - seq - 1;
  seq = seq_;
  frame = frame_;  // copied under the lock; the socket write happens outside it
  return Wait::kFrame;
}

void FrameStream::close() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
  }
  changed_.notify_all();
}

std::uint64_t FrameStream::published() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return seq_;
}

}  // namespace needle::display
