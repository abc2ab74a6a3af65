#pragma once
// The supervisor's transition log as JSON (summary.json of needle_controller and of the runner).
#include <nlohmann/json.hpp>

#include "firmware/control/supervisor.hpp"

namespace needle::app {

// [{cycle, t_s, from, to, reason}, ...] in the order the transitions happened.
nlohmann::json transitions_json(const control::Supervisor& supervisor);

}  // namespace needle::app
