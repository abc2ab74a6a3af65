// gtest main of the fault binaries: runs the tests, then prints the fault table.
#include <gtest/gtest.h>

#include "tests/fault/fault_run.hpp"

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  const int result = RUN_ALL_TESTS();
  needle::fault::print_table();
  return result;
}
