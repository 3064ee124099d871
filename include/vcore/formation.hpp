#pragma once
/// Umbrella header of module formation (paper section II).
#include "vcore/formation/core_penalty.hpp"
#include "vcore/formation/core_planner.hpp"
#include "vcore/formation/core_track.hpp"
#include "vcore/formation/formation_template.hpp"
#include "vcore/formation/laplacian_cost.hpp"
#include "vcore/formation/speed_allocation.hpp"
