#pragma once
/// @file work_units.hpp
/// What the planner charges a work budget (vcore::WorkMeter,
/// PlannerConfig::budget_clock = kWork) for each piece of work, in units of
/// about one microsecond of CPU on the calibration machine (2-core AMD EPYC
/// VM, Release build; docs/performance.md, "Work budgets"). The charges
/// only need to track CPU time in proportion and on the whole: the budget
/// bounds the tail, and the plan's CPU time is still measured and reported.
namespace vcore::opt {

/// One cost evaluation: this much per free control point and cost term
/// (the terms' loops and the L-BFGS step over 3 coordinates per point) ...
inline constexpr double kEvalUnitsPerPointTerm = 0.015;
/// ... plus this much per free control point for the L-BFGS two-loop
/// recursion (memory 16 pairs of vectors).
inline constexpr double kEvalUnitsPerPoint = 0.045;
/// One A* node expansion (26 neighbours, their cached states, the heap) ...
inline constexpr double kExpansionUnits = 0.2;
/// ... and each cell's first reading in a search (map state, clearance
/// points, avoided regions; also the searches for free cells near a
/// blocked start or goal).
inline constexpr double kCellReadUnits = 0.02;
/// One final-check sample (a map look-up and a curve point).
inline constexpr double kCheckSampleUnits = 0.04;

}  // namespace vcore::opt
