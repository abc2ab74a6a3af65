// libFuzzer entry point of one target: NEEDLE_FUZZ_TARGET names the function of
// fuzz_targets.hpp (set per executable in CMakeLists.txt).
#include "tests/fuzz/fuzz_targets.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return needle::fuzz::NEEDLE_FUZZ_TARGET(data, size);
}
