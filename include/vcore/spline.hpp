#pragma once
/// Umbrella header of module spline.
#include "vcore/spline/fit.hpp"
#include "vcore/spline/uniform_bspline.hpp"
