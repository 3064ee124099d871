#include "vcore/sim/sensing.hpp"

#include <algorithm>
#include <cmath>

#include "vcore/core/error.hpp"

namespace vcore::sim {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kDeg = M_PI / 180.0;
constexpr int kLevels = 3;  ///< near-field thinning levels
}  // namespace

DepthCameraConfig DepthCameraConfig::from(const SensorSpec& s, double map_resolution) {
  DepthCameraConfig c;
  c.fov_h_deg = s.fov_h_deg;
  c.fov_v_deg = s.fov_v_deg;
  c.range = s.range;
  c.rate_hz = s.rate_hz;
  c.resolution = map_resolution;
  c.ray_spacing_cells = s.ray_spacing_cells;
  return c;
}

void DepthCameraConfig::validate() const {
  require(fov_h_deg > 0 && fov_h_deg < 180, "DepthCameraConfig.fov_h_deg", fov_h_deg, "must be in (0, 180)");
  require(fov_v_deg > 0 && fov_v_deg < 180, "DepthCameraConfig.fov_v_deg", fov_v_deg, "must be in (0, 180)");
  require(std::isfinite(range) && range > 0, "DepthCameraConfig.range", range, "must be > 0");
  require(std::isfinite(rate_hz) && rate_hz > 0, "DepthCameraConfig.rate_hz", rate_hz, "must be > 0");
  require(std::isfinite(angular_step) && angular_step >= 0, "DepthCameraConfig.angular_step", angular_step,
          "must be >= 0 (0 = automatic)");
  require(std::isfinite(ray_spacing_cells) && ray_spacing_cells > 0, "DepthCameraConfig.ray_spacing_cells",
          ray_spacing_cells, "must be > 0");
  require(std::isfinite(resolution) && resolution > 0, "DepthCameraConfig.resolution", resolution, "must be > 0");
  const double step = angular_step > 0 ? angular_step : ray_spacing_cells * resolution / range;
  require(step >= 1e-4, "DepthCameraConfig.angular_step", step,
          "gives more than 10^4 rays per degree^-1; choose a coarser step");
}

double camera_yaw(const Vec3& v, double previous_yaw, double min_speed) {
  if (!v.allFinite() || std::hypot(v.x(), v.y()) < min_speed) return previous_yaw;
  return std::atan2(v.y(), v.x());
}

DepthCamera::DepthCamera(const DepthCameraConfig& config) : config_(config) {
  config_.validate();
  const double step = config_.angular_step > 0 ? config_.angular_step
                                               : config_.ray_spacing_cells * config_.resolution / config_.range;
  const double h = config_.fov_h_deg * kDeg, tv = std::tan(0.5 * config_.fov_v_deg * kDeg);
  // Within this distance neighbouring rays are at most one map cell apart:
  // every cell in view is crossed (range / ray_spacing_cells by default).
  const double cover = config_.resolution / step;
  const int nc = std::max(2, static_cast<int>(std::ceil(h / step)) + 1);
  for (int j = 0; j < nc; ++j) {
    const double a = -0.5 * h + h * j / (nc - 1);
    const double beta = std::atan(tv * std::cos(a));  // pinhole frustum at this azimuth
    const int nr = std::max(2, static_cast<int>(std::ceil(2 * beta / step)) + 1);
    columns_.push_back(Column{a, static_cast<int>(sin_el_.size()), nr});
    for (int i = 0; i < nr; ++i) {
      const double e = -beta + 2 * beta * i / (nr - 1);
      sin_el_.push_back(std::sin(e));
      cos_el_.push_back(std::cos(e));
      // Near-field thinning: the ray's level is the number of times 2 divides
      // both its column and its row index (capped); a level-l ray starts at
      // cover / 2^(l+1), where the rays of the levels above it, 2^(l+1)
      // steps apart, are one cell apart; the coarsest level at the camera.
      // (Until 2026-12-24 it started at range / 2^(l+1), and without
      // thinning every ray at range / 2: between the camera and range / 2 no
      // stretch was cleared completely, and a cell straight ahead on a
      // lattice hole stayed unknown all the way in.)
      int level = 0;
      if (config_.near_thinning)
        while (level < kLevels && ((j | i) & ((2 << level) - 1)) == 0) ++level;
      start_.push_back(!config_.near_thinning || level == kLevels ? 0.0 : cover / double(2 << level));
    }
  }
  ray_count_ = static_cast<int>(sin_el_.size());
}

SenseResult DepthCamera::sense(const World& world, const Vec3& p, double yaw, map::VoxelGrid& map) {
  SenseResult out;
  const Box3& bounds = world.bounds();
  if (!p.allFinite() || !std::isfinite(yaw) || !bounds.contains(p)) return out;
  const double range = config_.range;

  // Range prefilter.
  near_cyl_.clear();
  near_box_.clear();
  const auto& cyl = world.cylinders();
  const auto& box = world.boxes();
  for (int i = 0; i < static_cast<int>(cyl.size()); ++i)
    if (const double ex = cyl[i].center.x() - p.x(), ey = cyl[i].center.y() - p.y(), reach = range + cyl[i].radius;
        ex * ex + ey * ey <= reach * reach)
      near_cyl_.push_back(i);
  for (int i = 0; i < static_cast<int>(box.size()); ++i)
    if (aabb(box[i]).exteriorDistance(p) <= range) near_box_.push_back(i);
  out.shapes_in_range = static_cast<int>(near_cyl_.size() + near_box_.size());

  for (const Column& col : columns_) {
    const double az = yaw + col.azimuth;
    const double hx = std::cos(az), hy = std::sin(az);
    // Horizontal distance to the bounds' side faces.
    double s_exit = kInf;
    if (hx > 0) s_exit = std::min(s_exit, (bounds.max().x() - p.x()) / hx);
    if (hx < 0) s_exit = std::min(s_exit, (bounds.min().x() - p.x()) / hx);
    if (hy > 0) s_exit = std::min(s_exit, (bounds.max().y() - p.y()) / hy);
    if (hy < 0) s_exit = std::min(s_exit, (bounds.min().y() - p.y()) / hy);

    // Footprint spans of the shapes along this column's horizontal half-line.
    spans_.clear();
    for (int i : near_cyl_) {
      const Cylinder& c = cyl[i];
      const double fx = p.x() - c.center.x(), fy = p.y() - c.center.y();
      const double b = fx * hx + fy * hy;
      const double disc = b * b - (fx * fx + fy * fy - c.radius * c.radius);
      if (disc < 0) continue;
      const double sq = std::sqrt(disc);
      const double s_out = -b + sq;
      if (s_out < 0) continue;
      const double s_in = std::max(-b - sq, 0.0);
      if (s_in > range) continue;
      spans_.push_back(Span{s_in, s_out, 0.0, c.height});
    }
    for (int i : near_box_) {
      const Box& bx = box[i];
      const double cy = std::cos(bx.yaw), sy = std::sin(bx.yaw);
      const double qx = p.x() - bx.center.x(), qy = p.y() - bx.center.y();
      const double lo[2] = {cy * qx + sy * qy, -sy * qx + cy * qy};
      const double ld[2] = {cy * hx + sy * hy, -sy * hx + cy * hy};
      const double half[2] = {0.5 * bx.size.x(), 0.5 * bx.size.y()};
      double t0 = 0.0, t1 = kInf;
      bool miss = false;
      for (int k = 0; k < 2 && !miss; ++k) {
        if (std::abs(ld[k]) < 1e-12) {
          miss = std::abs(lo[k]) > half[k];
          continue;
        }
        double a = (-half[k] - lo[k]) / ld[k], c2 = (half[k] - lo[k]) / ld[k];
        if (a > c2) std::swap(a, c2);
        t0 = std::max(t0, a);
        t1 = std::min(t1, c2);
        miss = t0 > t1;
      }
      if (miss || t0 > range) continue;
      spans_.push_back(Span{t0, t1, bx.center.z() - 0.5 * bx.size.z(), bx.center.z() + 0.5 * bx.size.z()});
    }
    // Nearest first (insertion sort: a handful of spans).
    for (std::size_t a = 1; a < spans_.size(); ++a)
      for (std::size_t b = a; b > 0 && spans_[b].s_in < spans_[b - 1].s_in; --b) std::swap(spans_[b], spans_[b - 1]);

    for (int r = col.first; r < col.first + col.count; ++r) {
      const double ce = cos_el_[r], se = sin_el_[r];
      const Vec3 dir(ce * hx, ce * hy, se);
      double t_limit = std::min(range, s_exit / ce);
      if (se > 0) t_limit = std::min(t_limit, (bounds.max().z() - p.z()) / se);
      if (se < 0) t_limit = std::min(t_limit, (bounds.min().z() - p.z()) / se);
      double best = kInf;
      for (const Span& s : spans_) {
        const double t_in = s.s_in / ce;
        if (t_in >= best || t_in > t_limit) break;
        double za = -kInf, zb = kInf;
        if (std::abs(se) < 1e-12) {
          if (p.z() < s.z_lo || p.z() > s.z_hi) continue;
        } else {
          za = (s.z_lo - p.z()) / se;
          zb = (s.z_hi - p.z()) / se;
          if (za > zb) std::swap(za, zb);
        }
        const double ta = std::max({t_in, za, 0.0});
        const double tb = std::min(s.s_out / ce, zb);
        if (ta <= tb && ta < best) best = ta;
      }
      ++out.rays;
      const double s0 = start_[r];
      if (best <= t_limit) {
        ++out.hits;
        if (best > s0)
          map.insert_ray(s0 > 0 ? Vec3(p + s0 * dir) : p, p + best * dir, true);
        else
          map.set_occupied(p + best * dir);  // free space here is cleared by coarser rays
      } else if (t_limit > s0) {
        map.insert_ray(s0 > 0 ? Vec3(p + s0 * dir) : p, p + t_limit * dir, false);
      }
    }
  }
  return out;
}

}  // namespace vcore::sim
