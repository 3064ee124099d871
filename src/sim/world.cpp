#include "vcore/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "vcore/sim/scenario.hpp"  // build_world(const Scenario&, ...)

namespace vcore::sim {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kParallel = 1e-12;

/// Uniform in [0, 1) from the top 53 bits: identical on every platform.
double uniform01(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }
}  // namespace

// --- cylinder ---------------------------------------------------------------

double ray_cast(const Cylinder& c, const Vec3& o, const Vec3& d) {
  if (signed_distance(c, o) <= 0.0) return 0.0;
  double best = kInf;
  // Side: |(o + t d).xy - c|^2 = r^2, entering root only (origin is outside).
  const double fx = o.x() - c.center.x(), fy = o.y() - c.center.y();
  const double a = d.x() * d.x() + d.y() * d.y();
  if (a > kParallel) {
    const double b = fx * d.x() + fy * d.y();  // half of the linear coefficient
    const double cc = fx * fx + fy * fy - c.radius * c.radius;
    const double disc = b * b - a * cc;
    if (disc >= 0.0) {
      const double t = (-b - std::sqrt(disc)) / a;
      if (t >= 0.0) {
        const double z = o.z() + t * d.z();
        if (z >= 0.0 && z <= c.height) best = t;
      }
    }
  }
  // Caps z = 0 and z = height.
  if (std::abs(d.z()) > kParallel) {
    for (const double zc : {0.0, c.height}) {
      const double t = (zc - o.z()) / d.z();
      if (t >= 0.0 && t < best) {
        const double px = fx + t * d.x(), py = fy + t * d.y();
        if (px * px + py * py <= c.radius * c.radius) best = t;
      }
    }
  }
  return best;
}

// std::sqrt of the squares, not std::hypot: hypot's overflow guard made it
// the truth checker's largest cost (5 % of an E3 trial); world coordinates
// are metres, far from overflow.
double signed_distance(const Cylinder& c, const Vec3& p) {
  const double ex = p.x() - c.center.x(), ey = p.y() - c.center.y();
  const double dr = std::sqrt(ex * ex + ey * ey) - c.radius;
  const double dz = std::max(-p.z(), p.z() - c.height);
  const double ox = std::max(dr, 0.0), oz = std::max(dz, 0.0);
  const double out = std::sqrt(ox * ox + oz * oz);
  return out + std::min(std::max(dr, dz), 0.0);
}

Box3 aabb(const Cylinder& c) {
  return Box3(Vec3(c.center.x() - c.radius, c.center.y() - c.radius, 0.0),
              Vec3(c.center.x() + c.radius, c.center.y() + c.radius, c.height));
}

// --- box --------------------------------------------------------------------

namespace {
/// World -> box frame: rotate by -yaw about z (translation applied by caller).
inline Vec3 to_box(const Box& b, const Vec3& v) {
  const double cy = std::cos(b.yaw), sy = std::sin(b.yaw);
  return Vec3(cy * v.x() + sy * v.y(), -sy * v.x() + cy * v.y(), v.z());
}
}  // namespace

double ray_cast(const Box& b, const Vec3& o, const Vec3& d) {
  const Vec3 lo = to_box(b, o - b.center);
  const Vec3 ld = to_box(b, d);
  const Vec3 h = 0.5 * b.size;
  double tmin = -kInf, tmax = kInf;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(ld[i]) < kParallel) {
      if (std::abs(lo[i]) > h[i]) return kInf;
      continue;
    }
    double t1 = (-h[i] - lo[i]) / ld[i];
    double t2 = (h[i] - lo[i]) / ld[i];
    if (t1 > t2) std::swap(t1, t2);
    tmin = std::max(tmin, t1);
    tmax = std::min(tmax, t2);
    if (tmin > tmax) return kInf;
  }
  if (tmax < 0.0) return kInf;
  return std::max(tmin, 0.0);  // tmin < 0: origin inside
}

double signed_distance(const Box& b, const Vec3& p) {
  const Vec3 q = to_box(b, p - b.center).cwiseAbs() - 0.5 * b.size;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

Box3 aabb(const Box& b) {
  const double cy = std::abs(std::cos(b.yaw)), sy = std::abs(std::sin(b.yaw));
  const Vec3 h = 0.5 * b.size;
  const Vec3 e(cy * h.x() + sy * h.y(), sy * h.x() + cy * h.y(), h.z());
  return Box3(b.center - e, b.center + e);
}

// --- world ------------------------------------------------------------------

double World::ray_cast(const Vec3& origin, const Vec3& unit_dir, double max_range) const {
  double best = kInf;
  for (const Cylinder& c : cylinders_) best = std::min(best, sim::ray_cast(c, origin, unit_dir));
  for (const Box& b : boxes_) best = std::min(best, sim::ray_cast(b, origin, unit_dir));
  return best <= max_range ? best : kInf;
}

double World::distance(const Vec3& p) const {
  double best = kInf;
  for (const Cylinder& c : cylinders_) best = std::min(best, signed_distance(c, p));
  for (const Box& b : boxes_) best = std::min(best, signed_distance(b, p));
  return best;
}

World build_world(const WorldSpec& spec, std::uint64_t trial_seed, const Vec3List& clear_points) {
  std::mt19937_64 rng(trial_seed);
  World w(spec.bounds);
  // 1. fixed obstacles with jitter.
  for (const ObstacleSpec& o : spec.obstacles) {
    Vec3 c = o.center;
    for (int i = 0; i < 3; ++i)
      if (o.jitter[i] > 0) c[i] += (2.0 * uniform01(rng) - 1.0) * o.jitter[i];
    if (o.type == ObstacleSpec::Type::kCylinder)
      w.add(Cylinder{c.head<2>(), o.radius, o.height});
    else
      w.add(Box{c, o.size, o.yaw_deg * M_PI / 180.0});
  }
  // 2. forests, by rejection sampling.
  for (const ForestSpec& f : spec.generators) {
    GeneratorReport rep;
    rep.requested = f.count;
    const long long max_attempts = 200LL * f.count + 1000;
    while (rep.placed < f.count && rep.attempts < max_attempts) {
      ++rep.attempts;
      const double x = f.region_min.x() + uniform01(rng) * (f.region_max.x() - f.region_min.x());
      const double y = f.region_min.y() + uniform01(rng) * (f.region_max.y() - f.region_min.y());
      const double r = f.radius_min + uniform01(rng) * (f.radius_max - f.radius_min);
      bool ok = true;
      for (const Vec3& p : clear_points)
        if (std::hypot(p.x() - x, p.y() - y) - r < f.keep_clear) {
          ok = false;
          break;
        }
      if (ok)
        for (const Cylinder& c : w.cylinders())
          if (std::hypot(c.center.x() - x, c.center.y() - y) - r - c.radius < f.min_gap) {
            ok = false;
            break;
          }
      if (!ok) continue;
      w.add(Cylinder{Vec2(x, y), r, f.height});
      ++rep.placed;
    }
    w.generator_reports().push_back(rep);
  }
  return w;
}

World build_world(const Scenario& s, std::uint64_t trial_seed) {
  Vec3List pts = s.swarm.start;
  pts.insert(pts.end(), s.swarm.goals.begin(), s.swarm.goals.end());
  return build_world(s.world, trial_seed, pts);
}

}  // namespace vcore::sim
