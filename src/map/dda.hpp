#pragma once
/// @file dda.hpp
/// Private: 3-D DDA cell traversal (Amanatides & Woo 1987, "A fast voxel
/// traversal algorithm for ray tracing") in grid coordinates, where cell
/// (i, j, k) covers [i, i+1) x [j, j+1) x [k, k+1).
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>

namespace vcore::map::detail {

/// Parameter range [t0, t1] (of g0 + t (g1 - g0), t in [0, 1]) inside the box [0, ext].
struct Clip {
  double t0 = 0.0;
  double t1 = 1.0;
};

/// Clip the segment g0 -> g1 to the box [0, ext]; false when it misses it.
inline bool clip_segment(const Eigen::Vector3d& g0, const Eigen::Vector3d& g1, const Eigen::Vector3d& ext,
                         Clip& out) {
  double t0 = 0.0, t1 = 1.0;
  for (int a = 0; a < 3; ++a) {
    const double d = g1[a] - g0[a];
    if (d == 0.0) {
      if (!(g0[a] >= 0.0 && g0[a] <= ext[a])) return false;
      continue;
    }
    double ta = (0.0 - g0[a]) / d, tb = (ext[a] - g0[a]) / d;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  out.t0 = t0;
  out.t1 = t1;
  return true;
}

/// Visit, in order, every cell the clipped segment passes through:
/// visit(const Eigen::Vector3i& cell, bool last) -> bool (false stops).
/// Each step moves one axis towards the last cell, so the walk ends exactly
/// on the cell of the clipped end after |di| + |dj| + |dk| steps whatever the
/// rounding. Returns false when stopped by `visit`.
template <class Visit>
bool walk_cells(const Eigen::Vector3d& g0, const Eigen::Vector3d& g1, const Clip& clip,
                const Eigen::Vector3i& dims, Visit&& visit) {
  const Eigen::Vector3d d = g1 - g0;
  const Eigen::Vector3d a = g0 + clip.t0 * d, b = g0 + clip.t1 * d;
  Eigen::Vector3i c, e, step;
  Eigen::Vector3d t_max, t_delta;
  for (int k = 0; k < 3; ++k) {
    c[k] = std::clamp(static_cast<int>(std::floor(a[k])), 0, dims[k] - 1);
    e[k] = std::clamp(static_cast<int>(std::floor(b[k])), 0, dims[k] - 1);
    if (d[k] > 0.0) {
      step[k] = 1;
      t_delta[k] = 1.0 / d[k];
      t_max[k] = (c[k] + 1.0 - g0[k]) / d[k];
    } else if (d[k] < 0.0) {
      step[k] = -1;
      t_delta[k] = -1.0 / d[k];
      t_max[k] = (c[k] - g0[k]) / d[k];
    } else {
      step[k] = 0;
      t_delta[k] = t_max[k] = HUGE_VAL;
    }
  }
  for (;;) {
    const bool last = c == e;
    if (!visit(static_cast<const Eigen::Vector3i&>(c), last)) return false;
    if (last) return true;
    int axis = -1;
    double best = HUGE_VAL;
    for (int k = 0; k < 3; ++k)
      if (c[k] != e[k] && (axis < 0 || t_max[k] < best)) {
        axis = k;
        best = t_max[k];
      }
    c[axis] += step[axis];
    t_max[axis] += t_delta[axis];
  }
}

/// The same walk as walk_cells (the same cells in the same order), as
/// linear indices x + sx y + sxy z of a row-major grid of `dims`:
/// visit(std::int64_t index, int x, int y, int z, bool last) for every
/// cell, no early stop.
/// The depth camera's hot loop: scalar state in registers and the axis
/// choice by selects instead of branches (a diagonal ray's axis order is
/// what a branch predictor cannot learn).
template <class Visit>
void walk_indices(const Eigen::Vector3d& g0, const Eigen::Vector3d& g1, const Clip& clip,
                  const Eigen::Vector3i& dims, Visit&& visit) {
  const double d[3] = {g1[0] - g0[0], g1[1] - g0[1], g1[2] - g0[2]};
  const std::int64_t stride[3] = {1, dims[0], static_cast<std::int64_t>(dims[0]) * dims[1]};
  std::int64_t idx = 0, step[3];
  double t_max[3], t_delta[3];
  int left[3], cell[3], unit[3];  // cells still to go along each axis; the cell; +-1 or 0
  for (int k = 0; k < 3; ++k) {
    const double a = g0[k] + clip.t0 * d[k], b = g0[k] + clip.t1 * d[k];
    const int c = std::clamp(static_cast<int>(std::floor(a)), 0, dims[k] - 1);
    const int e = std::clamp(static_cast<int>(std::floor(b)), 0, dims[k] - 1);
    idx += c * stride[k];
    cell[k] = c;
    unit[k] = d[k] > 0.0 ? 1 : (d[k] < 0.0 ? -1 : 0);
    // e - c has the sign of d[k] (or is 0): both ends lie on the same line.
    left[k] = e > c ? e - c : c - e;
    if (d[k] > 0.0) {
      step[k] = stride[k];
      t_delta[k] = 1.0 / d[k];
      t_max[k] = (c + 1.0 - g0[k]) / d[k];
    } else if (d[k] < 0.0) {
      step[k] = -stride[k];
      t_delta[k] = -1.0 / d[k];
      t_max[k] = (c - g0[k]) / d[k];
    } else {
      step[k] = 0;
      t_delta[k] = t_max[k] = HUGE_VAL;
    }
    // An axis still to go with an infinite t_max (|d| below ~1e-300) would
    // tie with the exhausted axes' +inf below: take the general walk.
    if (left[k] > 0 && !(t_max[k] < HUGE_VAL && t_delta[k] < HUGE_VAL)) {
      walk_cells(g0, g1, clip, dims, [&](const Eigen::Vector3i& at, bool last) {
        visit(at[0] + stride[1] * at[1] + stride[2] * at[2], at[0], at[1], at[2], last);
        return true;
      });
      return;
    }
  }
  // walk_cells' choice: the smallest t_max among the axes not yet at the end
  // cell, the lowest axis on ties; an exhausted axis gets t_max = +inf.
  double tx = left[0] > 0 ? t_max[0] : HUGE_VAL, ty = left[1] > 0 ? t_max[1] : HUGE_VAL,
         tz = left[2] > 0 ? t_max[2] : HUGE_VAL;
  int lx = left[0], ly = left[1], lz = left[2];
  int x = cell[0], y = cell[1], z = cell[2];
  for (int n = lx + ly + lz; n > 0; --n) {
    visit(idx, x, y, z, false);
    const bool sx = tx <= ty && tx <= tz;
    const bool sy = !sx && ty <= tz;
    const bool sz = !sx && !sy;
    idx += sx ? step[0] : (sy ? step[1] : step[2]);
    x += sx ? unit[0] : 0;
    y += sy ? unit[1] : 0;
    z += sz ? unit[2] : 0;
    lx -= sx;
    ly -= sy;
    lz -= sz;
    tx = sx ? (lx > 0 ? tx + t_delta[0] : HUGE_VAL) : tx;
    ty = sy ? (ly > 0 ? ty + t_delta[1] : HUGE_VAL) : ty;
    tz = sz ? (lz > 0 ? tz + t_delta[2] : HUGE_VAL) : tz;
  }
  visit(idx, x, y, z, true);
}

}  // namespace vcore::map::detail
