#include "firmware/can/signal_codec.hpp"

#include <initializer_list>

#include "firmware/can/e2e.hpp"

namespace needle::can::signal_codec {
namespace {

bool is_finite(double v) { return v == v && v - v == 0.0; }  // false for NaN and +-inf

std::int64_t round_to_int(double v) {
  return v >= 0.0 ? static_cast<std::int64_t>(v + 0.5) : -static_cast<std::int64_t>(-v + 0.5);
}

std::uint64_t mask_of(const SignalLayout& s) { return (std::uint64_t{1} << s.length) - 1u; }

// Physical value -> raw integer, clamped to the raw range when the signal saturates.
std::int64_t to_raw(const SignalLayout& s, double value) {
  std::int64_t raw = round_to_int(value / s.factor);
  if (s.saturate) {
    const std::int64_t top = static_cast<std::int64_t>(mask_of(s) >> (s.is_signed ? 1 : 0));
    const std::int64_t bottom = s.is_signed ? -top - 1 : 0;
    raw = raw > top ? top : (raw < bottom ? bottom : raw);
  }
  return raw;
}

std::int64_t extract(const SignalLayout& s, std::uint64_t payload) {
  const std::uint64_t raw = (payload >> s.start_bit) & mask_of(s);
  const std::uint64_t sign = std::uint64_t{1} << (s.length - 1);
  if (s.is_signed && (raw & sign) != 0)
    return static_cast<std::int64_t>(raw) - static_cast<std::int64_t>(sign << 1);
  return static_cast<std::int64_t>(raw);
}

bool in_range(const SignalLayout& s, double value) {
  return value >= s.accept_min && value <= s.accept_max;
}

// The first failure of each check group; reported in the order the codec has always checked.
struct FirstFailure {
  CodecStatus by_role[4] = {CodecStatus::kOk, CodecStatus::kOk, CodecStatus::kOk, CodecStatus::kOk};
  void note(SignalRole role, CodecStatus status) {
    CodecStatus& first = by_role[static_cast<int>(role)];
    if (first == CodecStatus::kOk) first = status;
  }
  CodecStatus in_order(SignalRole a, SignalRole b, SignalRole c) const {
    for (const SignalRole role : {a, b, c}) {
      if (by_role[static_cast<int>(role)] != CodecStatus::kOk)
        return by_role[static_cast<int>(role)];
    }
    return CodecStatus::kOk;
  }
};

CodecStatus check_encode(const SignalLayout& s, double value) {
  if (s.role == SignalRole::kReserved)
    return value != 0.0 ? CodecStatus::kReservedBitsSet : CodecStatus::kOk;
  if (!is_finite(value)) return CodecStatus::kNotFinite;
  return in_range(s, value) ? CodecStatus::kOk : CodecStatus::kOutOfRange;
}

CodecStatus check_decode(const SignalLayout& s, std::int64_t raw, double value) {
  if (s.role == SignalRole::kReserved)
    return raw != 0 ? CodecStatus::kReservedBitsSet : CodecStatus::kOk;
  return in_range(s, value) ? CodecStatus::kOk : CodecStatus::kOutOfRange;
}

}  // namespace

CodecStatus check_header(const CanFrame& frame, MessageKind kind, std::uint8_t length,
                         FrameAddress& address) {
  address = classify(frame.id);
  if (address.kind == MessageKind::kUnknown) return CodecStatus::kUnknownId;
  if (address.kind != kind) return CodecStatus::kWrongKind;
  if (frame.length != length) return CodecStatus::kWrongLength;
  return CodecStatus::kOk;
}

CodecStatus check_protected(const CanFrame& frame, MessageKind kind, std::uint8_t length,
                            FrameAddress& address, std::uint32_t crc_identity) {
  const CodecStatus status = check_header(frame, kind, length, address);
  if (status != CodecStatus::kOk) return status;
  return e2e::check(frame, crc_identity) ? CodecStatus::kOk : CodecStatus::kBadCrc;
}

CodecStatus pack(const SignalLayout* signals, std::size_t count, std::uint32_t id,
                 std::uint8_t length, const double* values, CanFrame& frame,
                 std::uint32_t crc_identity) {
  FirstFailure failure;
  std::uint64_t payload = 0;
  bool crc = false;
  for (std::size_t i = 0; i < count; ++i) {
    const SignalLayout& s = signals[i];
    if (s.role == SignalRole::kCrc) {
      crc = true;
      continue;
    }
    const CodecStatus status = check_encode(s, values[i]);
    if (status != CodecStatus::kOk) {
      failure.note(s.role, status);
      continue;
    }
    payload |= (static_cast<std::uint64_t>(to_raw(s, values[i])) & mask_of(s)) << s.start_bit;
  }
  const CodecStatus status =
      failure.in_order(SignalRole::kReserved, SignalRole::kCounter, SignalRole::kValue);
  if (status != CodecStatus::kOk) return status;
  CanFrame f;
  f.id = id;
  f.length = length;
  for (std::uint8_t b = 0; b < length; ++b)
    f.data[b] = static_cast<std::uint8_t>(payload >> (8u * b));
  if (crc) e2e::protect(f, crc_identity);
  frame = f;
  return CodecStatus::kOk;
}

CodecStatus unpack(const SignalLayout* signals, std::size_t count, const CanFrame& frame,
                   double* values) {
  std::uint64_t payload = 0;
  for (std::uint8_t b = 0; b < frame.length && b < kMaxDataLength; ++b) {
    payload |= static_cast<std::uint64_t>(frame.data[b]) << (8u * b);
  }
  FirstFailure failure;
  for (std::size_t i = 0; i < count; ++i) {
    const std::int64_t raw = extract(signals[i], payload);
    values[i] = static_cast<double>(raw) * signals[i].factor;
    if (signals[i].role != SignalRole::kCrc)
      failure.note(signals[i].role, check_decode(signals[i], raw, values[i]));
  }
  return failure.in_order(SignalRole::kReserved, SignalRole::kValue, SignalRole::kCounter);
}

}  // namespace needle::can::signal_codec
