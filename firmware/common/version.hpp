#pragma once
// Firmware identity, reported in start-up logs and parameter-file compatibility checks.
namespace needle {
struct FirmwareVersion {
  int major;
  int minor;
  int patch;
};
FirmwareVersion firmware_version();
}  // namespace needle
