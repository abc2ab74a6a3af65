// Replays the fuzz targets' committed seed corpora and every crash the fuzzers found
// (tests/fuzz/regressions/<target>/) through the targets' bodies, in the normal build of every
// preset: an input that once crashed or broke an invariant must keep passing without libFuzzer.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "tests/fuzz/fuzz_targets.hpp"

namespace needle::fuzz {
namespace {

namespace fs = std::filesystem;
using Target = int (*)(const std::uint8_t*, std::size_t);

std::vector<std::uint8_t> read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in),
                                   std::istreambuf_iterator<char>());
}

// Runs `target` on every file of corpus/<name> and regressions/<name>; returns the count.
int replay(const std::string& name, Target target) {
  int inputs = 0;
  for (const char* folder : {"corpus", "regressions"}) {
    const fs::path dir = fs::path(NEEDLE_FUZZ_DIR) / folder / name;
    if (!fs::is_directory(dir)) continue;
    for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
      if (!entry.is_regular_file()) continue;
      const std::vector<std::uint8_t> bytes = read_bytes(entry.path());
      SCOPED_TRACE(entry.path().string());
      EXPECT_EQ(target(bytes.data(), bytes.size()), 0);  // aborts on a violated invariant
      ++inputs;
    }
  }
  return inputs;
}

TEST(FuzzReplay, CanFrames) { EXPECT_GT(replay("can_frames", can_frames), 0); }
TEST(FuzzReplay, Trace) { EXPECT_GT(replay("trace", trace), 0); }
TEST(FuzzReplay, ParamFile) { EXPECT_GT(replay("param_file", param_file), 0); }
#ifdef NEEDLE_FUZZ_HAVE_GP
TEST(FuzzReplay, GpParameters) { EXPECT_GT(replay("gp_parameters", gp_parameters), 0); }
#endif
TEST(FuzzReplay, Scenario) { EXPECT_GT(replay("scenario", scenario), 0); }

// Empty and one-byte inputs: the smallest cases libFuzzer always tries first.
TEST(FuzzReplay, TinyInputs) {
  const std::uint8_t byte = 0x7B;
  for (Target t : {can_frames, trace, param_file, scenario}) {
    EXPECT_EQ(t(&byte, 0), 0);
    EXPECT_EQ(t(&byte, 1), 0);
  }
}

}  // namespace
}  // namespace needle::fuzz
