#pragma once
// One generic, allocation-free pack/unpack over a generated frame layout
// (firmware/can/signal_layout.hpp): bit-field insert/extract with scaling, range check,
// saturation and E2E CRC. The codec's per-message functions only name the values.
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "firmware/can/can_frame.hpp"
#include "firmware/can/codec.hpp"
#include "firmware/can/signal_layout.hpp"

namespace needle::can::signal_codec {

// Checks values[i] against signals[i] (reserved, then counter, then values) and on success
// writes the whole frame, CRC included (keyed by crc_identity, 0: none). On error `frame` is
// untouched.
CodecStatus pack(const SignalLayout* signals, std::size_t count, std::uint32_t id,
                 std::uint8_t length, const double* values, CanFrame& frame,
                 std::uint32_t crc_identity);

// Extracts every signal of an already identified frame into values[i] (the CRC slot gets the raw
// CRC); checks reserved bits, then value ranges, then the counter (the first failure is returned).
// values is scratch until kOk: the template below hands it on only then.
CodecStatus unpack(const SignalLayout* signals, std::size_t count, const CanFrame& frame,
                   double* values);

// Identifier, kind and length of a received frame; check_protected adds the E2E CRC (keyed by
// crc_identity, 0: none).
CodecStatus check_header(const CanFrame& frame, MessageKind kind, std::uint8_t length,
                         FrameAddress& address);
CodecStatus check_protected(const CanFrame& frame, MessageKind kind, std::uint8_t length,
                            FrameAddress& address, std::uint32_t crc_identity);

// session_identity keys the CRC of the layouts that are session_keyed (the commands); other
// layouts ignore it.
template <std::size_t N>
CodecStatus pack(const FrameLayout<N>& layout, std::uint8_t node,
                 const std::array<double, N>& values, CanFrame& frame,
                 std::uint32_t session_identity = 0) {
  if (node < layout.first_node || node > layout.last_node) return CodecStatus::kUnknownId;
  return pack(layout.signals.data(), N, layout.function_code + node, layout.length, values.data(),
              frame, layout.session_keyed ? session_identity : 0);
}

// Inline so that, over a constexpr layout, the compiler folds it away.
inline bool has_crc(const SignalLayout* signals, std::size_t count) {
  for (std::size_t i = 0; i < count; ++i) {
    if (signals[i].role == SignalRole::kCrc) return true;
  }
  return false;
}

// Decodes a frame of `kind`; on kOk calls assign(node, values), so the message is written only
// then. An assign that returns a CodecStatus checks what the layout cannot (commands, states)
// and writes the message only when it returns kOk.
template <std::size_t N, typename Assign>
CodecStatus unpack(const FrameLayout<N>& layout, MessageKind kind, const CanFrame& frame,
                   Assign assign, std::uint32_t session_identity = 0) {
  FrameAddress address;
  std::array<double, N> values{};
  CodecStatus status = has_crc(layout.signals.data(), N)
                           ? check_protected(frame, kind, layout.length, address,
                                             layout.session_keyed ? session_identity : 0)
                           : check_header(frame, kind, layout.length, address);
  if (status == CodecStatus::kOk) status = unpack(layout.signals.data(), N, frame, values.data());
  if (status != CodecStatus::kOk) return status;
  if constexpr (std::is_void_v<decltype(assign(address.node, values))>) {
    assign(address.node, values);
    return CodecStatus::kOk;
  } else {
    return assign(address.node, values);
  }
}

}  // namespace needle::can::signal_codec
