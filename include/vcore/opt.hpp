#pragma once
/// @file opt.hpp
/// Umbrella header of module opt: cost terms (eq. 3, 6), the L-BFGS
/// optimizer, the A* front end and the EGO-Swarm style local planner.
#include "vcore/opt/astar.hpp"
#include "vcore/opt/cost_term.hpp"
#include "vcore/opt/cost_terms.hpp"
#include "vcore/opt/local_planner.hpp"
#include "vcore/opt/lbfgs.hpp"
#include "vcore/opt/optimizer.hpp"
