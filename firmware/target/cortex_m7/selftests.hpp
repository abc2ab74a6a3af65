#pragma once
// Self-tests of the firmware modules, run by the Cortex-M7 image under QEMU.
// A module adds its function declaration here and its entry to NEEDLE_MODULE_SELFTESTS;
// the definition lives in firmware/target/cortex_m7/selftest_<module>.cpp.

bool selftest_robot();
bool selftest_mpc();
bool selftest_gp();
bool selftest_clik();

// clang-format off
#define NEEDLE_MODULE_SELFTESTS \
    {"robot model", selftest_robot}, \
    {"tracking MPC", selftest_mpc}, \
    {"GP sliding-window prediction", selftest_gp}, \
    {"CLIK reference generation", selftest_clik},
// clang-format on
