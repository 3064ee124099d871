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
/// drone at altitude `z` whose goal is at `goal_z`, kept `keep` [m] off the
/// layer: half the way from goal_z to the layer, or more when that is less
/// than the drones' conflict distance (with the layer 0.8 m up, the middle
/// left 0.4 m between centres: two 0.2 m bodies touching; E3, drone 1
/// silent from 18 s, seed 8). On the goal's side of the layer: a ceiling
/// `keep` short of it (at `z` when it is already above it: never a bound
/// the plan starts beyond). Beyond the layer by `keep`, while
/// `far_from_goal`: stay beyond it (a floor, or a ceiling for a layer below
/// the goal), instead of crossing it on the way.
inline void tighten_layer_bound(opt::AltitudeCost::Limits& lim, double z, double goal_z, double layer,
                                bool far_from_goal, double keep = 0.0) {
  const double gap = std::max(0.5 * std::abs(layer - goal_z), keep);
  if (layer > goal_z && z > layer + gap && far_from_goal)
    lim.z_min = std::max(lim.z_min, layer + gap);
  else if (layer < goal_z && z < layer - gap && far_from_goal)
    lim.z_max = std::min(lim.z_max, layer - gap);
  else if (layer > goal_z)
    lim.z_max = std::min(lim.z_max, std::max(layer - gap, z));
  else
    lim.z_min = std::max(lim.z_min, std::min(layer + gap, z));
}

/// The bound that keeps a drone that hears nobody on its own separation
/// layer at `layer` (its goal at `goal_z`, the drone at `z`): within `band`
/// [m] of it on the far side from the goal, a floor at the layer and a
/// ceiling `band` above it for a layer above the goal (mirrored for one
/// below), never beyond where the drone is (it climbs or sinks to the
/// layer, then stays). The others keep `keep` off the layer
/// (tighten_layer_bound).
inline void hold_own_layer(opt::AltitudeCost::Limits& lim, double z, double goal_z, double layer, double band) {
  if (layer > goal_z) {
    lim.z_min = std::min(layer, z);
    lim.z_max = std::max(layer + band, z);
  } else {
    lim.z_max = std::max(layer, z);
    lim.z_min = std::min(layer - band, z);
  }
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
