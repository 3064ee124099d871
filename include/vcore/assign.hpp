#pragma once
/// @file assign.hpp
/// Umbrella header of module assign (paper section III-C: ALAS).
#include "vcore/assign/alas.hpp"
#include "vcore/assign/hungarian.hpp"
