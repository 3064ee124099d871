#pragma once
/// @file search.hpp
/// Umbrella header of module search (paper section III-B).
#include "vcore/search/boundary_search.hpp"
