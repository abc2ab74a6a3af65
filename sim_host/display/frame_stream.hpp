#pragma once
// Hands the display thread's newest frame to every streaming client. Each client waits on its
// own thread for a frame newer than the one it sent last; a client that falls behind gets the
// newest frame and skips the ones in between (counted), so no client ever holds up the display
// thread, another client, or the control loop.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>

namespace needle::display {

class FrameStream {
 public:
  enum class Wait { kFrame, kTimeout, kClosed };

  void publish(std::string frame);
  // seq: number of the last frame this client sent (0: none); updated with the one returned.
  // skipped: incremented by the frames this client never saw.
  Wait next(std::uint64_t& seq, std::string& frame, std::uint64_t& skipped,
            std::chrono::milliseconds timeout);
  void close();
  std::uint64_t published() const;

 private:
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::string frame_;
  std::uint64_t seq_ = 0;
  bool closed_ = false;
};

}  // namespace needle::display
