// needle_mpc_codegen <inputs.json> <output header>: emits the MPC's constants for the firmware.
#include <cstdio>
#include <fstream>
#include <sstream>

#include "codegen/mpc/mpc_constants.hpp"

int main(int argc, char** argv) {
  using namespace needle::codegen::mpc;
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s <mpc_problem.json> <output.hpp>\n", argv[0]);
    return 2;
  }
  std::ifstream in(argv[1], std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "needle_mpc_codegen: cannot read %s\n", argv[1]);
    return 1;
  }
  std::ostringstream text;
  text << in.rdbuf();
  ProblemInputs inputs;
  std::string error;
  if (!parse_inputs(text.str(), inputs, error)) {
    std::fprintf(stderr, "needle_mpc_codegen: %s: %s\n", argv[1], error.c_str());
    return 1;
  }
  const CondensedConstants constants = condense(inputs);
  const std::string header =
      render_header(inputs, constants, fnv1a64(text.str() + kGeneratorVersion));
  std::ofstream out(argv[2], std::ios::binary | std::ios::trunc);
  out << header;
  if (!out) {
    std::fprintf(stderr, "needle_mpc_codegen: cannot write %s\n", argv[2]);
    return 1;
  }
  return 0;
}
