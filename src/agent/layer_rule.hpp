#pragma once
/// @file layer_rule.hpp
/// Private: where a drone keeps, in altitude, off the separation layer of a
/// quiet neighbour (Additions::lost_link_layer; docs/integration.md,
/// "Delivery"). Pure, so that the tests take each case on its own.
#include <algorithm>
#include <cmath>

#include "vcore/core/types.hpp"
#include "vcore/opt/cost_terms.hpp"

namespace vcore::agent::detail {

/// Tightens `lim` for one quiet neighbour whose layer is at `layer`, for a
/// drone at altitude `z` whose goal is at `goal_z`. Below the layer's side
/// of the middle between goal_z and the layer: a ceiling at that middle
/// (at `z` when it is already above it: never a bound the plan starts
/// beyond). Beyond the layer by as much again, while `far_from_goal`: stay
/// beyond it (a floor, or a ceiling for a layer below the goal), instead
/// of crossing it on the way.
inline void tighten_layer_bound(opt::AltitudeCost::Limits& lim, double z, double goal_z, double layer,
                                bool far_from_goal) {
  const double mid = 0.5 * (layer + goal_z);
  const double gap = std::abs(layer - mid);
  if (layer > goal_z && z > layer + gap && far_from_goal)
    lim.z_min = std::max(lim.z_min, layer + gap);
  else if (layer < goal_z && z < layer - gap && far_from_goal)
    lim.z_max = std::min(lim.z_max, layer - gap);
  else if (layer > goal_z)
    lim.z_max = std::min(lim.z_max, std::max(mid, z));
  else
    lim.z_min = std::max(lim.z_min, std::min(mid, z));
}

/// The bound that keeps a drone that hears nobody on its own separation
/// layer at `layer` (its goal at `goal_z`, the drone at `z`): a floor at the
/// layer for a layer above the goal, a ceiling for one below, never beyond
/// where the drone is (it climbs or sinks to the layer, then stays). The
/// others keep to their side of the middle (tighten_layer_bound): with the
/// drone held on the layer the two are half the offset apart at least.
inline void hold_own_layer(opt::AltitudeCost::Limits& lim, double z, double goal_z, double layer) {
  if (layer > goal_z)
    lim.z_min = std::min(layer, z);
  else
    lim.z_max = std::max(layer, z);
}

/// Shortens the way from `from` through `via` to `goal` to its first
/// `length` metres (horizontally): `goal` becomes the point there, `via`
/// keeps the points before it, and `goal_velocity` the way's direction at
/// that point at `speed` (the plan flies on through it). A shorter way is
/// left as it is.
inline void cut_way(const Vec3& from, double length, Vec3List& via, Vec3& goal, Vec3& goal_velocity, double speed) {
  Vec3 last = from;
  double acc = 0.0;
  for (std::size_t k = 0; k <= via.size(); ++k) {
    const Vec3 next = k < via.size() ? via[k] : goal;
    const double seg = (next - last).head<2>().norm();
    if (seg > 1e-9 && acc + seg >= length) {
      const Vec3 dir = (next - last) / seg;  // per horizontal metre
      goal = last + dir * (length - acc);
      via.resize(k);
      Vec3 h = next - last;
      h.z() = 0.0;
      goal_velocity = h.normalized() * speed;
      return;
    }
    acc += seg;
    last = next;
  }
}

}  // namespace vcore::agent::detail
