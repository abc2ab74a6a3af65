# Tests of the tracking MPC.
add_library(needle_mpc_test_oracle STATIC mpc_oracle_data.cpp)
target_link_libraries(needle_mpc_test_oracle PUBLIC needle_firmware needle_test_support GTest::gtest
  PRIVATE needle_warnings)

needle_add_gtest(test_mpc_oracle_steps SOURCES test_mpc_oracle_steps.cpp
  LIBS needle_mpc_test_oracle needle_mpc_test_reference LABELS "unit;oracle")
needle_add_gtest(test_mpc_closed_loop SOURCES test_mpc_closed_loop.cpp
  LIBS needle_mpc_test_oracle LABELS "unit;oracle;alloc")

add_library(needle_mpc_test_reference STATIC dense_qp_reference.cpp)
target_link_libraries(needle_mpc_test_reference PUBLIC Eigen3::Eigen PRIVATE needle_warnings)
target_include_directories(needle_mpc_test_reference PUBLIC ${PROJECT_SOURCE_DIR})
needle_add_gtest(test_mpc_randomised SOURCES test_mpc_randomised.cpp
  LIBS needle_mpc_test_oracle needle_mpc_test_reference LABELS "unit;oracle")
if(CMAKE_CROSSCOMPILING)
  # 2000 cases took 333 s under qemu-aarch64; 400 keep the cross check at about a minute.
  target_compile_definitions(test_mpc_randomised PRIVATE NEEDLE_MPC_RANDOM_CASES=400)
endif()
needle_add_gtest(test_mpc_fgm_certificate SOURCES test_mpc_fgm_certificate.cpp
  LIBS needle_mpc_test_oracle needle_mpc_test_reference LABELS "unit;oracle;alloc")
# The fast-gradient solver the controller can run (MpcSolver::kFastGradient) against the oracle.
needle_add_gtest(test_mpc_fgm_oracle SOURCES test_mpc_fgm_oracle.cpp
  LIBS needle_mpc_test_oracle needle_mpc_test_reference LABELS "unit;oracle")
if(CMAKE_CROSSCOMPILING)
  # Every step is ~25 k gradient steps (7 joints): every fifth step took 128 s under qemu-aarch64,
  # every 20th keeps the cross check near 30 s.
  target_compile_definitions(test_mpc_fgm_oracle PRIVATE NEEDLE_MPC_FGM_ORACLE_STRIDE=20)
endif()

# Instruction budget of the worst control step of the MPC alone (7 joints), over the oracle's
# scenarios warm-started (driver: tests/timing/mpc_step_driver.cpp). Host, optimised,
# non-sanitizer builds with valgrind only (needle_add_instruction_budget skips the others).
find_program(NEEDLE_VALGRIND valgrind)
if(NEEDLE_VALGRIND AND NOT CMAKE_CROSSCOMPILING AND CMAKE_BUILD_TYPE MATCHES "^(Release|RelWithDebInfo)$")
  add_executable(mpc_step_driver ${PROJECT_SOURCE_DIR}/tests/timing/mpc_step_driver.cpp)
  target_link_libraries(mpc_step_driver PRIVATE needle_mpc_test_oracle needle_warnings)
  # Budget = measured worst step + 15 % (Release, GCC 12, glibc 2.36, x86-64): worst 2 582 304
  # instructions (mean 172 139) over the 900 stored steps (S3 near-limit approach, the cold step),
  # with the Newton step's face system by a Riccati recursion (4 311 576 / 196 744 with its dense
  # Cholesky; 4 628 700 / 201 757 before the velocity-run elimination and the 4-row Cholesky).
  needle_add_instruction_budget(mpc_step_instruction_budget DRIVER mpc_step_driver BUDGET 2970000)
endif()

# Not a test: prints what an a-priori iteration count with the state rows would cost
# (firmware/mpc/README.md, "Why no a-priori count for the state rows"), run by hand in
# host-release (NEEDLE_BUILD_HAND_RUN_TOOLS, tests/CMakeLists.txt).
if(NEEDLE_BUILD_HAND_RUN_TOOLS)
  add_executable(mpc_certification_study mpc_certification_study.cpp)
  target_link_libraries(mpc_certification_study PRIVATE needle_mpc_test_oracle needle_warnings)
endif()

needle_add_gtest(test_mpc_recursive_feasibility SOURCES test_mpc_recursive_feasibility.cpp
  LIBS needle_mpc_test_oracle needle_mpc_test_reference LABELS "unit;oracle")
if(CMAKE_CROSSCOMPILING)
  # 75 s under qemu-aarch64 with the host's case counts; a fifth keeps the cross check short.
  target_compile_definitions(test_mpc_recursive_feasibility PRIVATE NEEDLE_MPC_FEASIBILITY_DIVISOR=5)
endif()

# A joint held on its position limit by a clamped reference (the CLIK's at the end of its range).
needle_add_gtest(test_mpc_held_at_limit SOURCES test_mpc_held_at_limit.cpp
  LIBS needle_mpc_test_oracle needle_mpc_test_reference needle_robot LABELS "unit;oracle")
needle_add_gtest(test_mpc_face_riccati SOURCES test_mpc_face_riccati.cpp
  LIBS needle_mpc_test_oracle needle_mpc_test_reference LABELS "unit;oracle")
# The exact solve's QR with each reflector inside its row's support against the full QR.
needle_add_gtest(test_mpc_dense_factorisation SOURCES test_mpc_dense_factorisation.cpp
  LIBS needle_mpc LABELS "unit")
# The active-set method on the input box's faces against the dense reference.
needle_add_gtest(test_mpc_box_face_solve SOURCES test_mpc_box_face_solve.cpp
  LIBS needle_mpc_test_oracle needle_mpc_test_reference LABELS "unit;oracle")
if(CMAKE_CROSSCOMPILING OR NEEDLE_SANITIZE)
  # 1 500 + 600 cases took 352 s under qemu-aarch64 and 184 s with the sanitizers.
  target_compile_definitions(test_mpc_box_face_solve PRIVATE NEEDLE_MPC_FACE_CASES=400)
endif()
