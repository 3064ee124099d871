#pragma once
/// @file map.hpp
/// Umbrella header of module map (core parts only; the OctoMap adapter is
/// vcore/map/octomap_map.hpp in target vcore::octomap).
#include "vcore/map/occupancy_map.hpp"
#include "vcore/map/voxel_grid.hpp"
