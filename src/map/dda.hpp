#pragma once
/// @file dda.hpp
/// Private: 3-D DDA cell traversal (Amanatides & Woo 1987, "A fast voxel
/// traversal algorithm for ray tracing") in grid coordinates, where cell
/// (i, j, k) covers [i, i+1) x [j, j+1) x [k, k+1).
#include <Eigen/Core>
#include <algorithm>
#include <cmath>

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

}  // namespace vcore::map::detail
