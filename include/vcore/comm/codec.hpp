#pragma once
/// @file codec.hpp
/// A compact, versioned binary encoding of comm::Message for integrators
/// whose transport moves bytes (a raw radio, a serial link, UDP).
///
/// Frame (all integers and doubles little-endian, doubles IEEE-754):
///
/// | bytes | field                                                     |
/// |-------|-----------------------------------------------------------|
/// | 0-1   | magic 'V' 'C' (0x56 0x43)                                 |
/// | 2     | format version (kCodecVersion)                            |
/// | 3     | kind = MessageKind (0 trajectory .. 4 state)              |
/// | 4-7   | payload length in bytes (uint32)                          |
/// | 8-    | payload: the message's fields in declaration order; a    |
/// |       | spline is degree (int32), knot_span, start_time (double), |
/// |       | N (uint32), then 3N doubles column by column (x y z ...)  |
///
/// A trajectory of 30 control points takes 8 + 48 + 720 = 776 bytes.
/// decode() checks the frame and then the message with comm::validate();
/// it never reads past `size`, never allocates more than the limits allow
/// and never throws, whatever the bytes.
#include <cstddef>
#include <cstdint>
#include <ostream>
#include <vector>

#include "vcore/comm/messages.hpp"
#include "vcore/comm/validate.hpp"

namespace vcore::comm {

/// Version written by encode(); decode() accepts exactly this version.
/// 2: BoundaryResolvedMsg.resolution_time; 3: stamps, the trajectory's core
/// key, the core's issuer and receiver.
inline constexpr std::uint8_t kCodecVersion = 3;
/// Size of the frame header [bytes].
inline constexpr std::size_t kCodecHeaderSize = 8;

/// Appends the frame of `msg` to `out` (no validation: encode what you send).
void encode(const Message& msg, std::vector<std::uint8_t>& out);
/// The frame of `msg`.
std::vector<std::uint8_t> encode(const Message& msg);

enum class DecodeStatus : std::uint8_t {
  kOk = 0,      ///< a valid message was decoded into `out`
  kTruncated,   ///< fewer bytes than the header or the announced payload
  kBadMagic,    ///< the first two bytes are not 'V' 'C'
  kBadVersion,  ///< a format version this build does not read
  kBadKind,     ///< kind byte outside 0 .. 4
  kBadLength,   ///< payload length does not match the kind (or N exceeds max_control_points)
  kRefused,     ///< well-formed, but validate() refused it (see DecodeResult::rejection)
};
const char* to_string(DecodeStatus s) noexcept;
std::ostream& operator<<(std::ostream& os, DecodeStatus s);

struct DecodeResult {
  DecodeStatus status = DecodeStatus::kTruncated;
  /// The validation outcome when status is kRefused (kNone otherwise).
  Rejection rejection = Rejection::kNone;
  /// Bytes of the frame (header + payload) when the header and length were
  /// readable, so a stream of frames can be walked; 0 otherwise.
  std::size_t frame_size = 0;
};

/// Decodes the frame at the start of `data[0 .. size)`. On kOk `out` holds
/// the message; on any other status `out` is unspecified (never apply it).
/// Bytes after the frame are ignored (see frame_size).
DecodeResult decode(const std::uint8_t* data, std::size_t size, const ValidationLimits& limits,
                    Message& out) noexcept;
inline DecodeResult decode(const std::vector<std::uint8_t>& bytes, const ValidationLimits& limits,
                           Message& out) noexcept {
  return decode(bytes.data(), bytes.size(), limits, out);
}

}  // namespace vcore::comm
