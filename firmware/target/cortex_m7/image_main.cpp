// Self-test main of the Cortex-M7 image. It calls the firmware's hot functions so the linker
// keeps them (the symbol check then proves they need no heap and no exceptions) and checks
// their results against values known on the host. Exit status reaches QEMU via semihosting.
#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "firmware/target/cortex_m7/selftests.hpp"
#include "firmware/target/cortex_m7/semihosting.hpp"

namespace {

// Fixed-size Eigen factorisation links without malloc on this target.
bool selftest_eigen_fixed_size() {
  Eigen::Matrix<double, 7, 7> a = Eigen::Matrix<double, 7, 7>::Identity() * 4.0;
  a(0, 1) = a(1, 0) = 1.0;
  const Eigen::Matrix<double, 7, 1> b = Eigen::Matrix<double, 7, 1>::Ones();
  const Eigen::Matrix<double, 7, 1> x = a.ldlt().solve(b);
  return (a * x - b).norm() < 1e-12;
}

struct SelfTest {
  const char* name;
  bool (*run)();
};

// Each firmware module contributes one entry (see selftests.hpp).
const SelfTest kSelfTests[] = {{"eigen fixed-size LDLT", selftest_eigen_fixed_size},
                               NEEDLE_MODULE_SELFTESTS};

}  // namespace

extern "C" int image_main() {
  bool all_passed = true;
  for (const SelfTest& test : kSelfTests) {
    const bool passed = test.run();
    needle::semihosting::write(passed ? "PASS " : "FAIL ");
    needle::semihosting::write(test.name);
    needle::semihosting::write("\n");
    all_passed = all_passed && passed;
  }
  return all_passed ? 0 : 1;
}
