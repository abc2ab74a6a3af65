# Robot model tests (firmware/robot). Oracle data: tests/data/lbr_kdl_oracle.json (KDL).
needle_add_gtest(test_robot_kinematics_oracle SOURCES test_robot_kinematics_oracle.cpp
  LIBS needle_firmware LABELS "unit;oracle")
needle_add_gtest(test_robot_dynamics_oracle SOURCES test_robot_dynamics_oracle.cpp
  LIBS needle_firmware LABELS "unit;oracle")
needle_add_gtest(test_robot_jacobian_fd SOURCES test_robot_jacobian_fd.cpp
  LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_robot_dynamics_properties SOURCES test_robot_dynamics_properties.cpp
  LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_robot_singularities SOURCES test_robot_singularities.cpp
  LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_robot_rotation SOURCES test_robot_rotation.cpp
  LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_robot_joint_limits SOURCES test_robot_joint_limits.cpp
  LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_robot_alloc SOURCES test_robot_alloc.cpp
  LIBS needle_firmware LABELS "unit;alloc")
