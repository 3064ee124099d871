#include "vcore/comm/codec.hpp"

#include <cstring>
#include <new>

namespace vcore::comm {

namespace {

constexpr std::uint8_t kMagic0 = 0x56;  // 'V'
constexpr std::uint8_t kMagic1 = 0x43;  // 'C'

constexpr std::size_t kSplineFixed = 4 + 8 + 8 + 4;           // degree, dt, t0, N
// Trajectory: sender, sequence, stamp, core_version, core_issuer, spline.
// Core: sender, version, stamp, issuer, receiver, spline. Both 20 bytes
// before the spline, so one layout rule finds N.
constexpr std::size_t kTrajHead = 4 + 4 + 8 + 4 + 4;
constexpr std::size_t kTrajFixed = kTrajHead + kSplineFixed;
constexpr std::size_t kActivationSize = 3 * 4 + 8 + 12 * 8 + 4;
constexpr std::size_t kResolvedSize = 2 * 4 + 8 + 9 * 8 + 4 + 8;
constexpr std::size_t kStateSize = 4 + 8 + 9 * 8 + 1;

// ---- writing ---------------------------------------------------------------
struct Out {
  std::vector<std::uint8_t>& b;
  void u8(std::uint8_t v) { b.push_back(v); }
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void i32(std::int32_t v) { u32(static_cast<std::uint32_t>(v)); }
  void f64(double v) {
    std::uint64_t u;
    std::memcpy(&u, &v, sizeof u);
    for (int i = 0; i < 8; ++i) b.push_back(static_cast<std::uint8_t>(u >> (8 * i)));
  }
  void vec(const Vec3& v) {
    f64(v.x());
    f64(v.y());
    f64(v.z());
  }
  void spline(const SplineData& s) {
    i32(s.degree);
    f64(s.knot_span);
    f64(s.start_time);
    const auto n = static_cast<std::uint32_t>(s.control_points.cols());
    u32(n);
    const double* p = s.control_points.data();
    for (std::size_t i = 0; i < 3u * n; ++i) f64(p[i]);
  }
};

// ---- reading (the caller has checked the payload size already) --------------
struct In {
  const std::uint8_t* p;
  std::uint8_t u8() { return *p++; }
  std::uint32_t u32() {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
    p += 4;
    return v;
  }
  std::int32_t i32() { return static_cast<std::int32_t>(u32()); }
  double f64() {
    std::uint64_t u = 0;
    for (int i = 0; i < 8; ++i) u |= static_cast<std::uint64_t>(p[i]) << (8 * i);
    p += 8;
    double v;
    std::memcpy(&v, &u, sizeof v);
    return v;
  }
  Vec3 vec() {
    const double x = f64(), y = f64();
    return Vec3(x, y, f64());
  }
};

struct Encoder {
  Out& o;
  void operator()(const TrajectoryMsg& m) const {
    o.i32(m.sender);
    o.u32(m.sequence);
    o.f64(m.stamp);
    o.u32(m.core_version);
    o.i32(m.core_issuer);
    o.spline(m.spline);
  }
  void operator()(const CoreTrajectoryMsg& m) const {
    o.i32(m.sender);
    o.u32(m.version);
    o.f64(m.stamp);
    o.i32(m.issuer);
    o.i32(m.receiver);
    o.spline(m.spline);
  }
  void operator()(const ActivationMsg& m) const {
    o.i32(m.sender);
    o.i32(m.receiver);
    o.i32(m.initiator);
    o.f64(m.initiation_time);
    o.vec(m.collision_point);
    o.vec(m.endpoint1);
    o.vec(m.endpoint2);
    o.vec(m.search_direction);
    o.u32(m.hops);
  }
  void operator()(const BoundaryResolvedMsg& m) const {
    o.i32(m.sender);
    o.i32(m.initiator);
    o.f64(m.initiation_time);
    o.vec(m.collision_point);
    o.vec(m.boundary_point);
    o.vec(m.core_guide_point);
    o.u32(m.core_version);
    o.f64(m.resolution_time);
  }
  void operator()(const StateMsg& m) const {
    o.i32(m.sender);
    o.f64(m.time);
    o.vec(m.state.position);
    o.vec(m.state.velocity);
    o.vec(m.state.acceleration);
    o.u8(m.status);
  }
};

void read_spline(In& in, std::uint32_t n, SplineData& s) {
  s.degree = in.i32();
  s.knot_span = in.f64();
  s.start_time = in.f64();
  in.u32();  // N, read by the caller
  s.control_points.resize(3, n);
  double* p = s.control_points.data();
  for (std::size_t i = 0; i < 3u * n; ++i) p[i] = in.f64();
}

}  // namespace

void encode(const Message& msg, std::vector<std::uint8_t>& out) {
  const std::size_t start = out.size();
  Out o{out};
  o.u8(kMagic0);
  o.u8(kMagic1);
  o.u8(kCodecVersion);
  o.u8(static_cast<std::uint8_t>(msg.index()));
  o.u32(0);  // payload length, patched below
  std::visit(Encoder{o}, msg);
  const auto len = static_cast<std::uint32_t>(out.size() - start - kCodecHeaderSize);
  for (int i = 0; i < 4; ++i) out[start + 4 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(len >> (8 * i));
}

std::vector<std::uint8_t> encode(const Message& msg) {
  std::vector<std::uint8_t> out;
  encode(msg, out);
  return out;
}

const char* to_string(DecodeStatus s) noexcept {
  switch (s) {
    case DecodeStatus::kOk: return "ok";
    case DecodeStatus::kTruncated: return "truncated";
    case DecodeStatus::kBadMagic: return "bad_magic";
    case DecodeStatus::kBadVersion: return "bad_version";
    case DecodeStatus::kBadKind: return "bad_kind";
    case DecodeStatus::kBadLength: return "bad_length";
    case DecodeStatus::kRefused: return "refused";
  }
  return "?";
}

std::ostream& operator<<(std::ostream& os, DecodeStatus s) { return os << to_string(s); }

DecodeResult decode(const std::uint8_t* data, std::size_t size, const ValidationLimits& limits,
                    Message& out) noexcept {
  DecodeResult r;
  if (data == nullptr || size < 2) return r;  // kTruncated
  if (data[0] != kMagic0 || data[1] != kMagic1) {
    r.status = DecodeStatus::kBadMagic;
    return r;
  }
  if (size < kCodecHeaderSize) return r;
  if (data[2] != kCodecVersion) {
    r.status = DecodeStatus::kBadVersion;
    return r;
  }
  if (data[3] >= kNumMessageKinds) {
    r.status = DecodeStatus::kBadKind;
    return r;
  }
  const auto kind = static_cast<MessageKind>(data[3]);
  In head{data + 4};
  const std::uint32_t len = head.u32();
  const std::size_t frame = kCodecHeaderSize + static_cast<std::size_t>(len);
  if (size < frame) return r;  // kTruncated
  r.frame_size = frame;
  const std::uint8_t* payload = data + kCodecHeaderSize;

  // Payload length must be exactly what the kind (and N) implies.
  std::size_t expected = 0;
  std::uint32_t n = 0;
  switch (kind) {
    case MessageKind::kTrajectory:
    case MessageKind::kCore: {
      if (len < kTrajFixed) {
        r.status = DecodeStatus::kBadLength;
        return r;
      }
      In at_n{payload + kTrajFixed - 4};
      n = at_n.u32();
      if (n > static_cast<std::uint32_t>(limits.max_control_points)) {
        r.status = DecodeStatus::kBadLength;
        return r;
      }
      expected = kTrajFixed + 24u * static_cast<std::size_t>(n);
      break;
    }
    case MessageKind::kActivation: expected = kActivationSize; break;
    case MessageKind::kResolved: expected = kResolvedSize; break;
    case MessageKind::kState: expected = kStateSize; break;
  }
  if (len != expected) {
    r.status = DecodeStatus::kBadLength;
    return r;
  }

  try {
    In in{payload};
    switch (kind) {
      case MessageKind::kTrajectory: {
        TrajectoryMsg m;
        m.sender = in.i32();
        m.sequence = in.u32();
        m.stamp = in.f64();
        m.core_version = in.u32();
        m.core_issuer = in.i32();
        read_spline(in, n, m.spline);
        out = std::move(m);
        break;
      }
      case MessageKind::kCore: {
        CoreTrajectoryMsg m;
        m.sender = in.i32();
        m.version = in.u32();
        m.stamp = in.f64();
        m.issuer = in.i32();
        m.receiver = in.i32();
        read_spline(in, n, m.spline);
        out = std::move(m);
        break;
      }
      case MessageKind::kActivation: {
        ActivationMsg m;
        m.sender = in.i32();
        m.receiver = in.i32();
        m.initiator = in.i32();
        m.initiation_time = in.f64();
        m.collision_point = in.vec();
        m.endpoint1 = in.vec();
        m.endpoint2 = in.vec();
        m.search_direction = in.vec();
        m.hops = in.u32();
        out = m;
        break;
      }
      case MessageKind::kResolved: {
        BoundaryResolvedMsg m;
        m.sender = in.i32();
        m.initiator = in.i32();
        m.initiation_time = in.f64();
        m.collision_point = in.vec();
        m.boundary_point = in.vec();
        m.core_guide_point = in.vec();
        m.core_version = in.u32();
        m.resolution_time = in.f64();
        out = m;
        break;
      }
      case MessageKind::kState: {
        StateMsg m;
        m.sender = in.i32();
        m.time = in.f64();
        m.state.position = in.vec();
        m.state.velocity = in.vec();
        m.state.acceleration = in.vec();
        m.status = in.u8();
        out = m;
        break;
      }
    }
  } catch (const std::bad_alloc&) {
    r.status = DecodeStatus::kBadLength;
    return r;
  }
  r.rejection = validate(out, limits);
  r.status = r.rejection == Rejection::kNone ? DecodeStatus::kOk : DecodeStatus::kRefused;
  return r;
}

}  // namespace vcore::comm
