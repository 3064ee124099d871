// libFuzzer harness: comm::decode() on arbitrary bytes (scripts/fuzz.sh,
// docs/testing.md). Beyond "never crashes, never reads past the end" (ASan,
// UBSan), every accepted frame must satisfy:
//  - decode's result is consistent (kRefused carries the reason, every other
//    status carries kNone; frame_size lies within the input);
//  - comm::validate() accepts the decoded message;
//  - encoding it gives back exactly the frame's bytes (the format has one
//    encoding per message), and decoding that encoding gives kOk and the
//    same bytes again (round trip).
// A broken property aborts, so libFuzzer keeps the input as a crash artifact.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "vcore/comm/codec.hpp"
#include "vcore/comm/validate.hpp"

namespace {

using namespace vcore::comm;

ValidationLimits fuzz_limits() {
  ValidationLimits l;  // defaults, for a swarm of 8
  l.num_drones = 8;
  return l;
}

[[noreturn]] void broken(const char* property, const DecodeResult& r) {
  std::fprintf(stderr, "fuzz_codec: %s (status %s, rejection %s, frame_size %zu)\n", property,
               to_string(r.status), to_string(r.rejection), r.frame_size);
  std::abort();
}

bool same_bytes(const std::vector<std::uint8_t>& a, const std::uint8_t* b, std::size_t n) {
  return a.size() == n && std::equal(a.begin(), a.end(), b);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const ValidationLimits limits = fuzz_limits();
  Message first;
  const DecodeResult r = decode(data, size, limits, first);
  if ((r.status == DecodeStatus::kRefused) != (r.rejection != Rejection::kNone))
    broken("rejection is set exactly when the status is kRefused", r);
  if (r.frame_size > size) broken("frame_size within the input", r);
  if (r.status != DecodeStatus::kOk) return 0;

  if (r.frame_size < kCodecHeaderSize) broken("an accepted frame holds at least the header", r);
  if (validate(first, limits) != Rejection::kNone) broken("validate() accepts what decode() accepted", r);

  const std::vector<std::uint8_t> bytes = encode(first);
  if (!same_bytes(bytes, data, r.frame_size)) broken("encode(decode(frame)) == frame", r);
  // The appending overload writes the same frame after what is there.
  std::vector<std::uint8_t> appended{0xA5};
  encode(first, appended);
  if (appended.size() != bytes.size() + 1 || !std::equal(bytes.begin(), bytes.end(), appended.begin() + 1))
    broken("encode(msg, out) appends encode(msg)", r);

  Message second;
  const DecodeResult r2 = decode(bytes, limits, second);
  if (r2.status != DecodeStatus::kOk) broken("decode(encode(msg)) is kOk", r2);
  if (r2.frame_size != bytes.size()) broken("decode(encode(msg)) reads the whole frame", r2);
  if (second.index() != first.index()) broken("decode(encode(msg)) keeps the kind", r2);
  if (encode(second) != bytes) broken("encode(decode(encode(msg))) == encode(msg)", r2);
  return 0;
}
