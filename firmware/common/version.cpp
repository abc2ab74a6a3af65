#include "firmware/common/version.hpp"

namespace needle {
FirmwareVersion firmware_version() { return FirmwareVersion{0, 1, 0}; }
}  // namespace needle
