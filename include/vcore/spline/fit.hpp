#pragma once
/// @file fit.hpp
/// Least-squares fit of a uniform B-spline to waypoints sampled at the knots,
/// with boundary velocity and acceleration (EGO-Swarm's initial guess and
/// time re-allocation refit). A sparse banded solve.
#include <optional>

#include "vcore/spline/uniform_bspline.hpp"

namespace vcore::spline {

/// Sparse solver of the normal equations. Measured in benchmarks/bench_spline
/// (docs/performance.md): Eigen's SimplicialLDLT is the default.
enum class FitSolver {
  kEigenLDLT,  ///< Eigen::SimplicialLDLT on A^T W A (default, fastest measured)
  kCholmod,    ///< SuiteSparse CHOLMOD on the same system (when built with it)
};

const char* to_string(FitSolver s) noexcept;
/// True when this build has the CHOLMOD backend.
bool cholmod_available() noexcept;

struct FitConfig {
  int degree = 3;                          ///< p >= 1
  double knot_span = 0.1;                  ///< dt > 0 [s]; waypoint k is at t_0 + k dt
  double start_time = 0.0;                 ///< t_0 [s]
  std::optional<Vec3> start_velocity;      ///< m/s; constraint row when set (degree >= 2)
  std::optional<Vec3> start_acceleration;  ///< m/s^2; constraint row when set (degree >= 3)
  std::optional<Vec3> end_velocity;
  std::optional<Vec3> end_acceleration;
  double waypoint_weight = 1.0;            ///< row weight of the position rows
  double boundary_weight = 1.0;            ///< row weight of the derivative rows
  FitSolver solver = FitSolver::kEigenLDLT;
};

/// Fit: waypoints (K+1 >= 2 of them) at times t_0 + k dt, k = 0..K. The
/// result has K + p control points and duration K dt. When the system is
/// under-determined (degree > 5), a 1e-9-weighted (p+1)-th difference
/// regularizer picks the smoothest solution.
/// @throws ConfigError for an invalid config or non-finite input.
UniformBSpline fit_waypoints(const Vec3List& waypoints, const FitConfig& config);

}  // namespace vcore::spline
