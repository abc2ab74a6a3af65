#include "hal/port/can_port.hpp"

namespace needle::hal {

const char* to_string(BusState state) {
  switch (state) {
    case BusState::kErrorActive:
      return "error active";
    case BusState::kErrorWarning:
      return "error warning";
    case BusState::kErrorPassive:
      return "error passive";
    case BusState::kBusOff:
      return "bus off";
  }
  return "?";
}

}  // namespace needle::hal
