// Parameter sets of the LBR Med 7 R800 / LBR iiwa 7 R800 (tables copied from the public sources
// named in dynamics_parameters.hpp; the same tables drive shared/oracles/lbr_kdl_oracle.py).
#include "firmware/robot/dynamics_parameters.hpp"
#include "firmware/robot/types.hpp"

namespace needle::robot {

namespace {

constexpr std::array<double, 9> kIdentity = {1, 0, 0, 0, 1, 0, 0, 0, 1};
constexpr Vector3Data kZ = {0, 0, 1};
constexpr Vector3Data kNoRpy = {0, 0, 0};
constexpr Vector3Data kFloorGravity_m_s2 = {0.0, 0.0, -9.81};

// lbr_fri_ros2_stack joint frames (identical for its med7 and iiwa7 descriptions).
constexpr std::array<JointFrame, kJoints> kLbrStackJoints = {{
    {{0.0, 0.0, 0.1475}, kNoRpy, kIdentity, {0, 0, 1}},      // A1
    {{0.0, -0.0105, 0.1925}, kNoRpy, kIdentity, {0, 1, 0}},  // A2
    {{0.0, 0.0105, 0.2075}, kNoRpy, kIdentity, {0, 0, 1}},   // A3
    {{0.0, 0.0105, 0.1925}, kNoRpy, kIdentity, {0, -1, 0}},  // A4
    {{0.0, -0.0105, 0.2075}, kNoRpy, kIdentity, {0, 0, 1}},  // A5
    {{0.0, -0.0707, 0.1925}, kNoRpy, kIdentity, {0, 1, 0}},  // A6
    {{0.0, 0.0707, 0.091}, kNoRpy, kIdentity, {0, 0, 1}},    // A7
}};

// Rz(pi) Rx(pi/2) = Ry(pi) Rx(-pi/2) and Rx(pi/2), written out exactly.
constexpr std::array<double, 9> kRzPiRxHalfPi = {-1, 0, 0, 0, 0, 1, 0, 1, 0};
constexpr std::array<double, 9> kRxHalfPi = {1, 0, 0, 0, 0, -1, 0, 1, 0};

// IFL-CAMP/iiwa_stack iiwa7.urdf joint frames (every joint turns about its own z).
constexpr std::array<JointFrame, kJoints> kIiwaStackJoints = {{
    {{0.0, 0.0, 0.15}, kNoRpy, kIdentity, kZ},
    {{0.0, 0.0, 0.19}, {kPi / 2, 0.0, kPi}, kRzPiRxHalfPi, kZ},
    {{0.0, 0.21, 0.0}, {kPi / 2, 0.0, kPi}, kRzPiRxHalfPi, kZ},
    {{0.0, 0.0, 0.19}, {kPi / 2, 0.0, 0.0}, kRxHalfPi, kZ},
    {{0.0, 0.21, 0.0}, {-kPi / 2, kPi, 0.0}, kRzPiRxHalfPi, kZ},
    {{0.0, 0.0607, 0.19}, {kPi / 2, 0.0, 0.0}, kRxHalfPi, kZ},
    {{0.0, 0.081, 0.0607}, {-kPi / 2, kPi, 0.0}, kRzPiRxHalfPi, kZ},
}};

constexpr std::array<LinkInertial, kJoints> kMed7Links = {{
    {3.271499, {0.0, -0.034819, 0.123299}, {0.020611, 0.0, 0.0, 0.019667, 0.00366, 0.00729}},
    {3.886413, {0.0, 0.039793, 0.086944}, {0.030552, 0.0, 0.0, 0.028995, 0.005676, 0.009317}},
    {3.271499, {0.0, 0.034819, 0.123299}, {0.020611, 0.0, 0.0, 0.019667, -0.00366, 0.00729}},
    {3.886411, {0.0, -0.039793, 0.086944}, {0.030547, 0.0, 0.0, 0.028993, -0.005676, 0.009313}},
    {1.474048, {0.0, -0.029824, 0.076267}, {0.008179, 0.0, 0.0, 0.006879, 0.002704, 0.003709}},
    {2.316911, {-1.0e-06, 7.102e-02, 4.953e-03}, {0.006813, 0.0, 0.0, 0.006559, 0.0003, 0.004462}},
    {0.250108, {3.0e-06, -2.0e-06, 1.3782e-02}, {0.000165, 0.0, 0.0, 0.000165, 0.0, 0.000288}},
}};

constexpr std::array<LinkInertial, kJoints> kIiwa7LbrStackLinks = {{
    {3.394011, {0.0, -0.034819, 0.123299}, {0.021383, 0.0, 0.0, 0.020403, 0.003797, 0.007563}},
    {4.031991, {0.0, 0.039793, 0.086944}, {0.031697, 0.0, 0.0, 0.03008, 0.005889, 0.009666}},
    {3.394011, {0.0, 0.034819, 0.123299}, {0.021383, 0.0, 0.0, 0.020403, -0.003797, 0.007563}},
    {4.031989, {0.0, -0.039793, 0.086944}, {0.031695, 0.0, 0.0, 0.030079, -0.005889, 0.009665}},
    {1.529239, {0.0, -0.029824, 0.076267}, {0.008485, 0.0, 0.0, 0.007136, 0.002806, 0.003848}},
    {2.403626, {0.0, 0.07102, 0.00495}, {0.007067, 0.0, 0.0, 0.006804, 0.000311, 0.004629}},
    {0.259474, {3.0e-06, -2.0e-06, 1.3782e-02}, {0.000171, 0.0, 0.0, 0.000171, 0.0, 0.000299}},
}};

constexpr std::array<LinkInertial, kJoints> kIiwaStackLinks = {{
    {4.0, {0.0, -0.03, 0.12}, {0.1, 0.0, 0.0, 0.09, 0.0, 0.02}},
    {4.0, {0.0003, 0.059, 0.042}, {0.05, 0.0, 0.0, 0.018, 0.0, 0.044}},
    {3.0, {0.0, 0.03, 0.13}, {0.08, 0.0, 0.0, 0.075, 0.0, 0.01}},
    {2.7, {0.0, 0.067, 0.034}, {0.03, 0.0, 0.0, 0.01, 0.0, 0.029}},
    {1.7, {0.0001, 0.021, 0.076}, {0.02, 0.0, 0.0, 0.018, 0.0, 0.005}},
    {1.8, {0.0, 0.0006, 0.0004}, {0.005, 0.0, 0.0, 0.0036, 0.0, 0.0047}},
    {0.3, {0.0, 0.0, 0.02}, {0.001, 0.0, 0.0, 0.001, 0.0, 0.001}},
}};

// Drive-side estimates. KUKA publishes neither friction nor rotor inertia. Friction lies in the
// ranges reported for the LBR iiwa in shared/DESIGN.md section 3 (Fv 0.1-0.37 Nm s/rad,
// Fs 0.03-0.32 Nm). Reflected rotor inertia is an order-of-magnitude estimate (frameless motor
// ~1e-5 kg m^2 behind a ~160:1 harmonic drive on A1-A5, smaller motors on A6-A7).
constexpr JointData kModelRotorInertia_kg_m2 = {0.36, 0.36, 0.20, 0.20, 0.10, 0.03, 0.03};
constexpr FrictionParameters kModelFriction = {
    {0.35, 0.37, 0.25, 0.25, 0.15, 0.12, 0.10},
    {0.30, 0.32, 0.20, 0.20, 0.10, 0.05, 0.03},
    0.01,
};
// The simulator's truth differs from the model by 10-20 % per joint and has a sharper Coulomb edge.
constexpr JointData kTruthRotorInertia_kg_m2 = {0.40, 0.33, 0.23, 0.18, 0.11, 0.035, 0.027};
constexpr FrictionParameters kTruthFriction = {
    {0.31, 0.33, 0.28, 0.22, 0.17, 0.10, 0.11},
    {0.26, 0.28, 0.23, 0.17, 0.12, 0.04, 0.035},
    0.005,
};

constexpr DynamicsParameters kMed7Cad = {
    "LBR Med 7 R800, CAD (lbr_fri_ros2_stack med7_description.xacro)",
    kLbrStackJoints,
    kMed7Links,
    kModelRotorInertia_kg_m2,
    kModelFriction,
    kFloorGravity_m_s2,
};

constexpr DynamicsParameters kIiwa7IiwaStack = {
    "LBR iiwa 7 R800, IFL-CAMP iiwa_stack iiwa7.urdf",
    kIiwaStackJoints,
    kIiwaStackLinks,
    kTruthRotorInertia_kg_m2,
    kTruthFriction,
    kFloorGravity_m_s2,
};

constexpr DynamicsParameters kIiwa7LbrStack = {
    "LBR iiwa 7 R800, lbr_fri_ros2_stack iiwa7_description.xacro",
    kLbrStackJoints,
    kIiwa7LbrStackLinks,
    kTruthRotorInertia_kg_m2,
    kTruthFriction,
    kFloorGravity_m_s2,
};

}  // namespace

const DynamicsParameters& med7_cad_parameters() { return kMed7Cad; }
const DynamicsParameters& iiwa7_parameters() { return kIiwa7IiwaStack; }
const DynamicsParameters& iiwa7_lbr_stack_parameters() { return kIiwa7LbrStack; }

}  // namespace needle::robot
