#include "sim_host/display/pacer.hpp"

#include <thread>

namespace needle::display {

void Pacer::wait(double sim_t_s) {
  if (!(rate_ > 0.0)) return;
  if (!started_ || sim_t_s < origin_sim_s_) {  // first cycle, or the next run of the process
    started_ = true;
    origin_sim_s_ = sim_t_s;
    origin_wall_ = std::chrono::steady_clock::now();
    return;
  }
  const auto due =
      origin_wall_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                         std::chrono::duration<double>((sim_t_s - origin_sim_s_) / rate_));
  std::this_thread::sleep_until(due);
}

}  // namespace needle::display
