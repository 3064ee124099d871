#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "vcore/comm/codec.hpp"

using namespace vcore;
using namespace vcore::comm;

namespace {

ValidationLimits limits4() {
  ValidationLimits l;
  l.num_drones = 4;
  return l;
}

Vec3 rvec(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-100.0, 100.0);
  return Vec3(u(rng), u(rng), u(rng));
}

SplineData rspline(std::mt19937& rng, int n) {
  SplineData s;
  s.degree = 3;
  s.knot_span = std::uniform_real_distribution<double>(0.05, 1.0)(rng);
  s.start_time = std::uniform_real_distribution<double>(0.0, 1e6)(rng);
  s.control_points.resize(3, n);
  for (int i = 0; i < n; ++i) s.control_points.col(i) = rvec(rng);
  return s;
}

// One valid message of each kind, random values from `rng`.
std::vector<Message> samples(std::mt19937& rng) {
  std::vector<Message> v;
  TrajectoryMsg t{1, 77, rspline(rng, 30)};
  t.stamp = 12.25;
  t.core_version = 4;
  t.core_issuer = 2;
  v.push_back(t);
  CoreTrajectoryMsg c{2, 5, rspline(rng, 4)};
  c.issuer = 0;
  c.receiver = 3;
  c.stamp = 12.5;
  v.push_back(c);
  ActivationMsg a;
  a.sender = 0;
  a.receiver = 3;
  a.initiator = 1;
  a.initiation_time = 12.5;
  a.collision_point = rvec(rng);
  a.endpoint1 = rvec(rng);
  a.endpoint2 = rvec(rng);
  a.search_direction = rvec(rng).normalized();
  a.hops = 3;
  v.push_back(a);
  BoundaryResolvedMsg b;
  b.sender = 3;
  b.initiator = 1;
  b.initiation_time = 13.0;
  b.collision_point = rvec(rng);
  b.boundary_point = rvec(rng);
  b.core_guide_point = rvec(rng);
  b.core_version = 9;
  b.resolution_time = 13.75;
  v.push_back(b);
  StateMsg s;
  s.sender = 2;
  s.time = 14.0;
  s.state.position = rvec(rng);
  s.state.velocity = rvec(rng) / 10.0;
  s.state.acceleration = rvec(rng) / 10.0;
  s.status = 200;
  v.push_back(s);
  return v;
}

// Equality of every field, via the encoding of the decoded value.
bool same(const Message& a, const Message& b) { return a.index() == b.index() && encode(a) == encode(b); }

}  // namespace

TEST(Codec, RoundTripEveryKindExactly) {
  const std::uint32_t seed = 4242;
  std::mt19937 rng(seed);
  for (int rep = 0; rep < 20; ++rep) {
    for (const Message& m : samples(rng)) {
      const auto bytes = encode(m);
      Message out;
      const DecodeResult r = decode(bytes, limits4(), out);
      ASSERT_EQ(r.status, DecodeStatus::kOk) << kind_of(m) << " seed " << seed << " rep " << rep;
      EXPECT_EQ(r.frame_size, bytes.size());
      ASSERT_TRUE(same(m, out)) << kind_of(m);
    }
  }
  // Field-level spot check (not only via the encoder).
  TrajectoryMsg t{1, 77, rspline(rng, 30)};
  t.stamp = 12.25;
  t.core_version = 4;
  t.core_issuer = 2;
  Message out;
  const auto bytes = encode(t);
  EXPECT_EQ(bytes.size(), 776u);
  ASSERT_EQ(decode(bytes, limits4(), out).status, DecodeStatus::kOk);
  const auto& t2 = std::get<TrajectoryMsg>(out);
  EXPECT_EQ(t2.sequence, 77u);
  EXPECT_EQ(t2.stamp, 12.25);
  EXPECT_EQ(t2.core_version, 4u);
  EXPECT_EQ(t2.core_issuer, 2);
  EXPECT_EQ(t2.spline.knot_span, t.spline.knot_span);
  EXPECT_EQ(t2.spline.control_points, t.spline.control_points);
}

TEST(Codec, HeaderIsLittleEndianAndVersioned) {
  const auto bytes = encode(StateMsg{});
  ASSERT_EQ(bytes.size(), kCodecHeaderSize + 85);
  EXPECT_EQ(bytes[0], 'V');
  EXPECT_EQ(bytes[1], 'C');
  EXPECT_EQ(bytes[2], kCodecVersion);
  EXPECT_EQ(bytes[3], 4);
  EXPECT_EQ(bytes[4], 85);
  EXPECT_EQ(bytes[5] | bytes[6] | bytes[7], 0);
  Message out;
  auto b = bytes;
  b[2] = kCodecVersion + 1;
  EXPECT_EQ(decode(b, limits4(), out).status, DecodeStatus::kBadVersion);
  b = bytes;
  b[0] = 'X';
  EXPECT_EQ(decode(b, limits4(), out).status, DecodeStatus::kBadMagic);
  b = bytes;
  b[3] = 5;
  EXPECT_EQ(decode(b, limits4(), out).status, DecodeStatus::kBadKind);
  b = bytes;
  b[4] = 84;  // length disagrees with the kind
  EXPECT_EQ(decode(b, limits4(), out).status, DecodeStatus::kBadLength);
  EXPECT_EQ(decode(nullptr, 0, limits4(), out).status, DecodeStatus::kTruncated);
}

TEST(Codec, ValidatesContent) {
  std::mt19937 rng(7);
  TrajectoryMsg t{1, 1, rspline(rng, 10)};
  t.spline.control_points(2, 4) = std::numeric_limits<double>::quiet_NaN();
  Message out;
  DecodeResult r = decode(encode(t), limits4(), out);
  EXPECT_EQ(r.status, DecodeStatus::kRefused);
  EXPECT_EQ(r.rejection, Rejection::kNonFinite);
  StateMsg s;
  s.sender = 4;  // unknown with 4 drones
  r = decode(encode(s), limits4(), out);
  EXPECT_EQ(r.status, DecodeStatus::kRefused);
  EXPECT_EQ(r.rejection, Rejection::kUnknownSender);
  // More control points than the limit: refused before any allocation.
  ValidationLimits small = limits4();
  small.max_control_points = 20;
  EXPECT_EQ(decode(encode(TrajectoryMsg{1, 1, rspline(rng, 30)}), small, out).status, DecodeStatus::kBadLength);
  // A hostile N = 2^32 - 1 with a short payload.
  auto b = encode(TrajectoryMsg{1, 1, rspline(rng, 4)});
  // N sits after the header (8), sender, sequence, stamp, core key (24) and degree, dt, t0 (20).
  constexpr std::size_t kN = 8 + 24 + 20;
  b[kN] = b[kN + 1] = b[kN + 2] = b[kN + 3] = 0xFF;
  EXPECT_EQ(decode(b, limits4(), out).status, DecodeStatus::kBadLength);
}

// Every proper prefix of a valid frame is refused as truncated, never decoded.
TEST(Codec, EveryTruncationIsRefused) {
  std::mt19937 rng(99);
  for (const Message& m : samples(rng)) {
    const auto bytes = encode(m);
    for (std::size_t n = 0; n < bytes.size(); ++n) {
      Message out;
      const DecodeResult r = decode(bytes.data(), n, limits4(), out);
      EXPECT_EQ(r.status, DecodeStatus::kTruncated) << kind_of(m) << " prefix " << n;
    }
  }
}

// A stream of frames is walked with frame_size.
TEST(Codec, StreamOfFrames) {
  std::mt19937 rng(5);
  const auto msgs = samples(rng);
  std::vector<std::uint8_t> stream;
  for (const auto& m : msgs) encode(m, stream);
  std::size_t at = 0, i = 0;
  while (at < stream.size()) {
    Message out;
    const DecodeResult r = decode(stream.data() + at, stream.size() - at, limits4(), out);
    ASSERT_EQ(r.status, DecodeStatus::kOk) << "frame " << i;
    ASSERT_TRUE(same(out, msgs[i]));
    at += r.frame_size;
    ++i;
  }
  EXPECT_EQ(i, msgs.size());
}

// Fuzz: random buffers, random bit flips and byte overwrites of valid frames.
// Law: decode never crashes, never reports a frame longer than the buffer,
// and whatever it accepts passes validate().
TEST(Codec, FuzzNeverCrashesAndOnlyAcceptsValid) {
  const std::uint32_t seed = 123456;
  std::mt19937 rng(seed);
  const auto l = limits4();
  std::uniform_int_distribution<int> byte(0, 255);
  int accepted = 0, refused = 0;
  for (int it = 0; it < 20000; ++it) {
    std::vector<std::uint8_t> b;
    const int mode = it % 3;
    if (mode == 0) {  // pure garbage, sometimes with a valid-looking header
      b.resize(std::uniform_int_distribution<std::size_t>(0, 900)(rng));
      for (auto& x : b) x = static_cast<std::uint8_t>(byte(rng));
      if (b.size() >= 4 && it % 2) {
        b[0] = 'V';
        b[1] = 'C';
        b[2] = kCodecVersion;
        b[3] = static_cast<std::uint8_t>(byte(rng) % 5);
      }
    } else {  // a valid frame, mutated
      const auto msgs = samples(rng);
      b = encode(msgs[static_cast<std::size_t>(it) % msgs.size()]);
      const int flips = std::uniform_int_distribution<int>(1, 4)(rng);
      for (int f = 0; f < flips; ++f) {
        const auto pos = std::uniform_int_distribution<std::size_t>(0, b.size() - 1)(rng);
        if (mode == 1)
          b[pos] ^= static_cast<std::uint8_t>(1u << (byte(rng) % 8));
        else
          b[pos] = static_cast<std::uint8_t>(byte(rng));
      }
      if (it % 7 == 0) b.resize(std::uniform_int_distribution<std::size_t>(0, b.size())(rng));
    }
    Message out;
    const DecodeResult r = decode(b.data(), b.size(), l, out);
    ASSERT_LE(r.frame_size, b.size()) << "seed " << seed << " iteration " << it;
    if (r.status == DecodeStatus::kOk) {
      ++accepted;
      ASSERT_EQ(validate(out, l), Rejection::kNone) << "seed " << seed << " iteration " << it;
    } else {
      ++refused;
      if (r.status == DecodeStatus::kRefused) {
        ASSERT_NE(r.rejection, Rejection::kNone);
      }
    }
  }
  // Both outcomes occur (bit flips in a coordinate's low bits stay valid).
  EXPECT_GT(accepted, 0) << "seed " << seed;
  EXPECT_GT(refused, 0) << "seed " << seed;
}
