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
/// Refitted 2026-12-25 for vcore's own L-BFGS (opt/lbfgs.hpp): with the
/// charges fitted to libLBFGS (0.015 and 0.045) solve-bound plans took
/// 0.62-0.73x the CPU they were charged (E3, E3-dense, E4, E5, E6, two
/// trials each at 1.5 m/s, docs/performance.md "vcore's own L-BFGS").
inline constexpr double kEvalUnitsPerPointTerm = 0.012;
/// ... plus this much per free control point for the L-BFGS two-loop
/// recursion (memory 16 pairs of vectors, SIMD dot products).
inline constexpr double kEvalUnitsPerPoint = 0.02;
/// A* (refitted 2026-12-25 on 18 031 searches of E3, E3-dense, E4, E5 and
/// E6 timed one by one, docs/performance.md "Work budgets": the first
/// charges, 0.2 per expansion and 0.02 per cell, counted 2.2-3.0x less than
/// the CPU the searches took, so A*-heavy plans overran their budgets):
/// one node expansion (26 neighbours, their cached states, the heap; a
/// large search's expansions cost up to twice this, and charging them by the
/// open list's size was tried and left out: docs/performance.md) ...
inline constexpr double kExpansionUnits = 0.22;
/// ... each cell's first reading in a search (its map state: mostly a
/// cache miss on the map and one on the search's node) ...
inline constexpr double kCellReadUnits = 0.1;
/// ... the clearance points read for it, when the search keeps one (up to
/// 10 map look-ups, mostly of cells nearby: cached) ...
inline constexpr double kClearanceReadUnits = 0.1;
/// ... a look-up in the free hints (a hash look-up) ...
inline constexpr double kHintLookupUnits = 0.1;
/// ... and each search's set-up (the box, the ends' nearest free cells).
inline constexpr double kSearchUnits = 3.0;
/// One final-check sample (a map look-up and a curve point).
inline constexpr double kCheckSampleUnits = 0.04;

}  // namespace vcore::opt
