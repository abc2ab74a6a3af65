#pragma once
// Self-tests of the firmware modules, run by the Cortex-M7 image under QEMU.
// A module adds its function declaration here and its entry to NEEDLE_MODULE_SELFTESTS;
// the definition lives in firmware/target/cortex_m7/selftest_<module>.cpp.

// clang-format off
#define NEEDLE_MODULE_SELFTESTS
// clang-format on
