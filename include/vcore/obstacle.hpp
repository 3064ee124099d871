#pragma once
/// @file obstacle.hpp
/// Umbrella header of module obstacle (paper section III-A, Alg. 1).
#include "vcore/obstacle/detector.hpp"
