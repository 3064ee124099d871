#include "vcore/sim/truth.hpp"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "vcore/core/error.hpp"

namespace vcore::sim {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
/// FCL is consulted for every shape whose analytic clearance is below
/// body_radius + this margin [m] (far shapes cannot collide).
constexpr double kFclMargin = 0.05;

/// One true shape: analytic signed distance plus its FCL geometry.
struct Shape {
  Box3 box;  ///< AABB
  bool is_cylinder = true;
  Cylinder cyl;
  Box bx;
  std::shared_ptr<fcl::CollisionGeometryd> geom;
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  double sdf(const Vec3& p) const { return is_cylinder ? signed_distance(cyl, p) : signed_distance(bx, p); }
};

/// Minimum of the (convex) signed distance along a -> b: golden-section
/// search on s in [0, 1]. Returns the value and writes the arg-min point.
double min_along(const Shape& sh, const Vec3& a, const Vec3& b, Vec3& at) {
  const Vec3 d = b - a;
  if (d.squaredNorm() < 1e-24) {
    at = a;
    return sh.sdf(a);
  }
  constexpr double g = 0.6180339887498949;
  double lo = 0.0, hi = 1.0;
  double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
  double f1 = sh.sdf(a + x1 * d), f2 = sh.sdf(a + x2 * d);
  for (int it = 0; it < 48; ++it) {  // 0.618^48 < 1e-10 of the step length
    if (f1 <= f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - g * (hi - lo);
      f1 = sh.sdf(a + x1 * d);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + g * (hi - lo);
      f2 = sh.sdf(a + x2 * d);
    }
  }
  // The ends too (the minimum may sit on an end; golden section only approaches it).
  double best = std::min(f1, f2);
  double s = f1 <= f2 ? x1 : x2;
  const double fa = sh.sdf(a), fb = sh.sdf(b);
  if (fa < best) best = fa, s = 0.0;
  if (fb < best) best = fb, s = 1.0;
  at = a + s * d;
  return best;
}
}  // namespace

struct TruthChecker::Impl {
  std::vector<Shape> shapes;
  Box3 bounds;
  double radius = 0.2;
  double horizon = 2.0;
};

TruthChecker::TruthChecker(const World& world, double body_radius, double clearance_horizon)
    : impl_(std::make_unique<Impl>()) {
  require(std::isfinite(body_radius) && body_radius > 0, "TruthChecker.body_radius", body_radius, "must be > 0");
  require(std::isfinite(clearance_horizon) && clearance_horizon > 0, "TruthChecker.clearance_horizon",
          clearance_horizon, "must be > 0");
  impl_->bounds = world.bounds();
  impl_->radius = body_radius;
  impl_->horizon = clearance_horizon;
  for (const Cylinder& c : world.cylinders()) {
    Shape s;
    s.is_cylinder = true;
    s.cyl = c;
    s.box = aabb(c);
    s.geom = std::make_shared<fcl::Cylinderd>(c.radius, c.height);  // centred, axis z
    s.tf.translation() = Vec3(c.center.x(), c.center.y(), 0.5 * c.height);
    impl_->shapes.push_back(std::move(s));
  }
  for (const Box& b : world.boxes()) {
    Shape s;
    s.is_cylinder = false;
    s.bx = b;
    s.box = aabb(b);
    s.geom = std::make_shared<fcl::Boxd>(b.size.x(), b.size.y(), b.size.z());
    s.tf.linear() = Eigen::AngleAxisd(b.yaw, Vec3::UnitZ()).toRotationMatrix();
    s.tf.translation() = b.center;
    impl_->shapes.push_back(std::move(s));
  }
}

TruthChecker::~TruthChecker() = default;
TruthChecker::TruthChecker(TruthChecker&&) noexcept = default;
TruthChecker& TruthChecker::operator=(TruthChecker&&) noexcept = default;

double TruthChecker::body_radius() const noexcept { return impl_->radius; }

bool TruthChecker::segment_in_bounds(const Vec3& a, const Vec3& b) const {
  return impl_->bounds.contains(a) && impl_->bounds.contains(b);
}

SegmentCheck TruthChecker::check_segment(const Vec3& a, const Vec3& b) const {
  SegmentCheck out;
  if (!a.allFinite() || !b.allFinite()) {
    out.collides = true;  // a non-finite executed path is never safe
    out.min_clearance = 0.0;
    return out;
  }
  const double r = impl_->radius;
  Box3 seg(a.cwiseMin(b), a.cwiseMax(b));
  const Box3 reach(seg.min().array() - impl_->horizon, seg.max().array() + impl_->horizon);

  // The swept body: a capsule along a-b (a sphere for a zero-length step).
  const Vec3 d = b - a;
  const double len = d.norm();
  fcl::Transform3d cap_tf = fcl::Transform3d::Identity();
  cap_tf.translation() = 0.5 * (a + b);
  if (len > 1e-9) cap_tf.linear() = Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), d / len).toRotationMatrix();
  const fcl::Capsuled capsule(r, std::max(len, 1e-9));
  const fcl::Sphered sphere(r);
  const fcl::CollisionGeometryd* body = len > 1e-9 ? static_cast<const fcl::CollisionGeometryd*>(&capsule)
                                                   : static_cast<const fcl::CollisionGeometryd*>(&sphere);

  for (int i = 0; i < static_cast<int>(impl_->shapes.size()); ++i) {
    const Shape& sh = impl_->shapes[i];
    if (!reach.intersects(sh.box)) continue;
    Vec3 at;
    const double c = std::max(0.0, min_along(sh, a, b, at));
    if (c < out.min_clearance) {
      out.min_clearance = c;
      out.closest_point = at;
      out.obstacle = i;
    }
    if (c < r + kFclMargin && !out.collides) {
      fcl::CollisionRequestd req(1, true);
      fcl::CollisionResultd res;
      fcl::collide(body, cap_tf, sh.geom.get(), sh.tf, req, res);
      if (res.isCollision()) {
        out.collides = true;
        out.contact_point = res.numContacts() > 0 ? Vec3(res.getContact(0).pos) : at;
      }
    }
  }
  if (out.min_clearance > impl_->horizon) {
    out.min_clearance = kInf;
    out.obstacle = -1;
  }
  if (!out.collides) out.contact_point = out.closest_point;
  return out;
}

double segment_segment_distance(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
  // Minimise |p0 + s u - (q0 + t v)|^2 over the unit square (s, t).
  const Vec3 u = p1 - p0, v = q1 - q0, w = p0 - q0;
  const double a = u.dot(u), b = u.dot(v), c = v.dot(v), dd = u.dot(w), e = v.dot(w);
  constexpr double eps = 1e-18;
  double s = 0.0, t = 0.0;
  auto clamp01 = [](double x) { return std::clamp(x, 0.0, 1.0); };
  if (a < eps && c < eps) return w.norm();
  if (a < eps) {
    t = clamp01(e / c);
  } else if (c < eps) {
    s = clamp01(-dd / a);
  } else {
    const double den = a * c - b * b;
    s = den > eps * a * c ? clamp01((b * e - c * dd) / den) : 0.0;
    t = (b * s + e) / c;  // best t for this s
    if (t < 0.0) {
      t = 0.0;
      s = clamp01(-dd / a);
    } else if (t > 1.0) {
      t = 1.0;
      s = clamp01((b - dd) / a);
    }
  }
  return (w + s * u - t * v).norm();
}

double synchronous_distance(const Vec3& a0, const Vec3& a1, const Vec3& b0, const Vec3& b1) {
  const Vec3 w = a0 - b0, dv = (a1 - a0) - (b1 - b0);
  const double dd = dv.squaredNorm();
  const double s = dd < 1e-24 ? 0.0 : std::clamp(-w.dot(dv) / dd, 0.0, 1.0);
  return (w + s * dv).norm();
}

}  // namespace vcore::sim
