// The generated layout (codegen/can/frame_table.json -> needle_bus_layout.hpp) against the
// generated DBC and an independent DBC decoder: every codec frame round-trips through
// firmware/can/signal_codec at random and at extreme values, the DBC's signals are the layout's,
// both outputs carry the same inputs hash (made from the same table by the same generator), and
// the drives' PDO mappings (firmware/can/pdo_mapping.hpp) map the same bits.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <string>

#include "firmware/can/bus_layout.hpp"
#include "firmware/can/pdo_mapping.hpp"
#include "firmware/can/signal_codec.hpp"
#include "tests/hal/dbc_parser.hpp"

#ifndef NEEDLE_DBC_PATH
#error "NEEDLE_DBC_PATH must name hal/dbc/needle_bus.dbc"
#endif

namespace needle::can {
namespace {

const test::DbcFile& dbc() {
  static const test::DbcFile file = test::parse_dbc_file(NEEDLE_DBC_PATH);
  return file;
}

// A value the codec must accept for signal s: uniform in its range, or one of the ends.
double accepted_value(const SignalLayout& s, std::mt19937& rng) {
  if (s.role == SignalRole::kReserved || s.role == SignalRole::kCrc) return 0.0;
  const double lo = std::ceil(s.accept_min / s.factor), hi = std::floor(s.accept_max / s.factor);
  const double raw_top = std::ldexp(1.0, s.length - (s.is_signed ? 1 : 0)) - 1.0;
  const double raw_bottom = s.is_signed ? -raw_top - 1.0 : 0.0;
  switch (rng() % 4) {
    case 0:
      return std::fmax(lo, raw_bottom) * s.factor;
    case 1:
      return std::fmin(hi, raw_top) * s.factor;
    default:
      return std::uniform_real_distribution<double>(s.accept_min, s.accept_max)(rng);
  }
}

template <std::size_t N>
void check_layout(const FrameLayout<N>& layout, MessageKind kind, std::uint8_t node) {
  SCOPED_TRACE(to_string(kind));
  const std::uint32_t id = layout.function_code + node;
  ASSERT_EQ(classify(id).kind, kind);
  const test::DbcMessage& message = dbc().messages.at(id);
  ASSERT_EQ(message.length, layout.length);
  ASSERT_EQ(message.signals.size(), N);
  std::mt19937 rng(id);
  for (int trial = 0; trial < 2000; ++trial) {
    std::array<double, N> in{};
    for (std::size_t i = 0; i < N; ++i) in[i] = accepted_value(layout.signals[i], rng);
    CanFrame frame;
    ASSERT_EQ(signal_codec::pack(layout, node, in, frame), CodecStatus::kOk);
    std::array<double, N> out{};
    ASSERT_EQ(signal_codec::unpack(layout, kind, frame,
                                   [&](std::uint8_t from, const std::array<double, N>& v) {
                                     EXPECT_EQ(from, node);
                                     out = v;
                                   }),
              CodecStatus::kOk);
    const auto by_dbc = test::dbc_decode(dbc(), frame);
    ASSERT_TRUE(by_dbc.has_value());
    for (std::size_t i = 0; i < N; ++i) {
      const SignalLayout& s = layout.signals[i];
      const test::DbcSignal& d = message.signals[i];
      EXPECT_EQ(d.start_bit, s.start_bit);
      EXPECT_EQ(d.length, s.length);
      EXPECT_EQ(d.is_signed, s.is_signed);
      EXPECT_DOUBLE_EQ(d.factor, s.factor);
      EXPECT_DOUBLE_EQ(by_dbc->at(d.name), out[i]) << d.name;
      if (s.role == SignalRole::kCrc) continue;
      // Half a unit of quantisation, after clamping to the raw range where the signal saturates.
      const double top = (std::ldexp(1.0, s.length - (s.is_signed ? 1 : 0)) - 1.0) * s.factor;
      const double expected =
          s.saturate ? std::fmin(std::fmax(in[i], s.is_signed ? -top - s.factor : 0.0), top)
                     : in[i];
      EXPECT_NEAR(out[i], expected, 0.5 * s.factor * (1 + 1e-9)) << d.name << " = " << in[i];
    }
  }
}

TEST(CanFrameTable, EveryCodecFrameRoundTripsThroughTheLayoutAndTheDbc) {
  for (std::uint8_t node = kFirstDriveNode; node <= kLastDriveNode; ++node) {
    check_layout(layout::kDriveTorqueCommand, MessageKind::kDriveTorqueCommand, node);
    check_layout(layout::kDrivePositionCommand, MessageKind::kDrivePositionCommand, node);
    check_layout(layout::kDriveMotionFeedback, MessageKind::kDriveMotionFeedback, node);
    check_layout(layout::kDriveStatusFeedback, MessageKind::kDriveStatusFeedback, node);
  }
  check_layout(layout::kTrackerHeader, MessageKind::kTrackerHeader, kTrackerNode);
  check_layout(layout::kTrackerPositionXy, MessageKind::kTrackerPositionXy, kTrackerNode);
  check_layout(layout::kTrackerPositionZQw, MessageKind::kTrackerPositionZQw, kTrackerNode);
  check_layout(layout::kTrackerQuaternionXyz, MessageKind::kTrackerQuaternionXyz, kTrackerNode);
}

// The commands' CRC is keyed by the master's session identity: the layout says so, the DBC
// says so on exactly those frames, and a frame packed with an identity fails without it.
template <std::size_t N>
void check_keyed(const FrameLayout<N>& layout, MessageKind kind, bool keyed) {
  SCOPED_TRACE(to_string(kind));
  EXPECT_EQ(layout.session_keyed, keyed);
  for (std::uint8_t node = kFirstDriveNode; node <= kLastDriveNode; ++node) {
    const auto& comments = dbc().signal_comments;
    const auto it = comments.find(layout.function_code + node);
    const bool commented = it != comments.end() && it->second.count("Crc") == 1 &&
                           it->second.at("Crc").find("session identity") != std::string::npos;
    EXPECT_EQ(commented, keyed) << "node " << int(node);
  }
  std::mt19937 rng(7);
  std::array<double, N> in{};
  for (std::size_t i = 0; i < N; ++i) in[i] = accepted_value(layout.signals[i], rng);
  CanFrame frame;
  ASSERT_EQ(signal_codec::pack(layout, kFirstDriveNode, in, frame, 0xC0FFEE01u), CodecStatus::kOk);
  auto ignore = [](std::uint8_t, const std::array<double, N>&) {};
  EXPECT_EQ(signal_codec::unpack(layout, kind, frame, ignore, 0xC0FFEE01u), CodecStatus::kOk);
  EXPECT_EQ(signal_codec::unpack(layout, kind, frame, ignore),
            keyed ? CodecStatus::kBadCrc : CodecStatus::kOk);
}

TEST(CanFrameTable, OnlyTheCommandsAreKeyedByTheSessionIdentity) {
  check_keyed(layout::kDriveTorqueCommand, MessageKind::kDriveTorqueCommand, true);
  check_keyed(layout::kDrivePositionCommand, MessageKind::kDrivePositionCommand, true);
  check_keyed(layout::kDriveMotionFeedback, MessageKind::kDriveMotionFeedback, false);
  check_keyed(layout::kDriveStatusFeedback, MessageKind::kDriveStatusFeedback, false);
}

TEST(CanFrameTable, ValuesOutsideTheAcceptedRangeAreRefused) {
  CanFrame frame;
  frame.id = 0x123;
  const CanFrame before = frame;
  EXPECT_EQ(signal_codec::pack(layout::kDriveMotionFeedback, 3,
                               {std::nextafter(limit::kPosition_rad, 4.0), 0.0, 1.0, 0.0}, frame),
            CodecStatus::kOutOfRange);
  EXPECT_EQ(signal_codec::pack(layout::kDriveMotionFeedback, 3, {0.0, NAN, 1.0, 0.0}, frame),
            CodecStatus::kNotFinite);
  EXPECT_EQ(signal_codec::pack(layout::kDriveMotionFeedback, 3, {0.0, 0.0, 241.0, 0.0}, frame),
            CodecStatus::kOutOfRange);
  EXPECT_EQ(signal_codec::pack(layout::kDriveMotionFeedback, 8, {0.0, 0.0, 1.0, 0.0}, frame),
            CodecStatus::kUnknownId);
  EXPECT_EQ(signal_codec::pack(layout::kTrackerPositionZQw, kTrackerNode, {0.0, 1.0, 1.0, 0.0, 0.0},
                               frame),
            CodecStatus::kReservedBitsSet);
  EXPECT_EQ(frame, before);
}

// The drives' PDO mappings (written by SDO at start-up) map the same bits as the table.
template <std::size_t N>
void expect_same_bits(const PdoMapping& mapping, const FrameLayout<N>& frame) {
  EXPECT_EQ(mapping.cob_base, frame.function_code);
  ASSERT_EQ(mapping.entry_count, N);
  EXPECT_EQ(pdo::mapped_bytes(mapping), frame.length);
  int start_bit = 0;
  for (std::size_t i = 0; i < N; ++i) {
    EXPECT_EQ(start_bit, frame.signals[i].start_bit) << i;
    EXPECT_EQ(static_cast<int>(mapping.entries[i] & 0xFF), frame.signals[i].length) << i;
    start_bit += static_cast<int>(mapping.entries[i] & 0xFF);
  }
}

TEST(CanFrameTable, DrivePdoMappingsMapTheTablesBits) {
  expect_same_bits(pdo::kTorqueCommand, layout::kDriveTorqueCommand);
  expect_same_bits(pdo::kPositionCommand, layout::kDrivePositionCommand);
  expect_same_bits(pdo::kMotionFeedback, layout::kDriveMotionFeedback);
  expect_same_bits(pdo::kStatusFeedback, layout::kDriveStatusFeedback);
}

std::string dbc_inputs_hash() {
  std::ifstream in(NEEDLE_DBC_PATH);
  std::string first_line;
  std::getline(in, first_line);
  const std::string key = "inputs hash ";
  const auto at = first_line.find(key);
  return at == std::string::npos ? "" : first_line.substr(at + key.size(), 16);
}

TEST(CanFrameTable, DbcAndHeaderComeFromTheSameTable) {
  EXPECT_NE(dbc_inputs_hash(), "");
  EXPECT_EQ(std::stoull(dbc_inputs_hash(), nullptr, 16), kBusLayoutInputsHash)
      << "hal/dbc/needle_bus.dbc is stale: run hal/dbc/generate_needle_dbc.py";
}

}  // namespace
}  // namespace needle::can
