#pragma once
// The candump log writer lives in hal/port/candump_log.hpp (the controller logs its bus too).
#include "hal/port/candump_log.hpp"

namespace needle::sim {
using hal::CandumpLogPort;
using hal::format_candump_line;
using hal::parse_candump_line;
}  // namespace needle::sim
