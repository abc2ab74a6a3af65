#include "hal/app/supervisor_json.hpp"

#include "firmware/common/dimensions.hpp"

namespace needle::app {

nlohmann::json transitions_json(const control::Supervisor& supervisor) {
  nlohmann::json a = nlohmann::json::array();
  const control::TransitionLog& log = supervisor.log();
  for (int i = 0; i < log.size(); ++i) {
    const control::Transition& t = log.at(i);
    a.push_back({{"cycle", t.cycle},
                 {"t_s", static_cast<double>(t.cycle) * kSamplePeriod_s},
                 {"from", control::mode_name(t.from)},
                 {"to", control::mode_name(t.to)},
                 {"reason", control::reason_name(t.reason)}});
  }
  return a;
}

}  // namespace needle::app
