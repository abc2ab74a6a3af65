#pragma once
// The fuzz targets' bodies. Each returns 0 (libFuzzer's convention) and aborts on a violated
// invariant. libfuzzer_entry.cpp turns one of them into LLVMFuzzerTestOneInput (clang build);
// test_fuzz_regressions (test_fuzz_replay.cpp) runs all of them over the committed corpora (every
// preset).
#include <cstddef>
#include <cstdint>

namespace needle::fuzz {

// A stream of CAN frames through every decoder, the E2E check, the tracker assembler and the
// CiA 402 state machines (input format: fuzz_can_frames.cpp).
int can_frames(const std::uint8_t* data, std::size_t size);
// codegen/trace: parse_trace on the input as CSV text.
int trace(const std::uint8_t* data, std::size_t size);
// codegen/param_file: parse_param_document on the input, then PayloadReader over the payload.
int param_file(const std::uint8_t* data, std::size_t size);
// codegen/gp: from_payload ("needle.gp_parameters") on the input as JSON.
int gp_parameters(const std::uint8_t* data, std::size_t size);
// sim_host/sim: parse_scenario on the input as JSON.
int scenario(const std::uint8_t* data, std::size_t size);

}  // namespace needle::fuzz
