#pragma once
/// @file optimizer.hpp
/// The generic control-point optimizer of eq. (3) and (6): minimizes
/// sum_k weight_k * J_k(Q) over the free control points with L-BFGS
/// (vcore's own, libLBFGS or NLopt's LD_LBFGS behind one config).
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "vcore/core/cpu_budget.hpp"
#include "vcore/opt/cost_term.hpp"

namespace vcore::opt {

/// One term of the weighted sum (the weight is lambda of eq. 3 / 6).
struct WeightedTerm {
  double weight = 1.0;           ///< lambda >= 0 (0 skips the term)
  const CostTerm* term = nullptr;  ///< not owned; must outlive the call
};

enum class SolverKind {
  kLBFGS,       ///< vcore's own L-BFGS (lbfgs.hpp): More-Thuente line search, Eigen vector code
  kLibLBFGS,    ///< libLBFGS 1.10 (Debian liblbfgs-dev), More-Thuente line search
  kNLoptLBFGS,  ///< NLopt 2.7 LD_LBFGS with explicit vector storage
};
const char* to_string(SolverKind k) noexcept;
std::ostream& operator<<(std::ostream& os, SolverKind k);

struct SolverConfig {
  /// Backend. vcore's own L-BFGS is the default: the same iterates as
  /// libLBFGS (same line search, same stop tests) at 0.55-0.8x its CPU per
  /// solve, and NLopt's slower still (benchmarks/bench_opt.cpp,
  /// docs/performance.md).
  SolverKind kind = SolverKind::kLBFGS;
  int max_iterations = 200;         ///< L-BFGS iterations (EGO-Swarm: 200), >= 1
  int max_evaluations = 600;        ///< objective evaluations, >= 1 (NLopt stops on these)
  int memory = 16;                  ///< L-BFGS memory m (EGO-Swarm: 16), in [1, 64]
  /// Converged when |grad| < gradient_tolerance * max(1, |x|) (EGO-Swarm: 0.01).
  double gradient_tolerance = 1e-2;
  /// Converged when the cost fell by less than this relative amount over
  /// the last 3 iterations (libLBFGS "past/delta"; NLopt ftol_rel); 0 = off.
  double relative_cost_tolerance = 1e-5;
  /// Wall-clock budget of one minimize() [s]; 0 = none (deterministic).
  double max_seconds = 0.0;
  /// @throws ConfigError naming the field ("SolverConfig.memory", ...).
  void validate() const;
};

enum class SolveStatus {
  kConverged,    ///< a convergence test was met
  kApproximate,  ///< stopped by iterations / evaluations / time / line search, cost not above the start
  kFailed,       ///< non-finite cost, invalid problem, or cost above the start
};
const char* to_string(SolveStatus s) noexcept;
std::ostream& operator<<(std::ostream& os, SolveStatus s);

struct SolveResult {
  SolveStatus status = SolveStatus::kFailed;
  double cost = 0.0;          ///< weighted cost at the returned point
  double initial_cost = 0.0;  ///< weighted cost at the start point
  int iterations = 0;         ///< L-BFGS iterations (NLopt: improving evaluations)
  int evaluations = 0;        ///< objective + gradient evaluations
  double compute_ms = 0.0;    ///< wall time of minimize() [ms]
  std::string detail;         ///< the backend's stop reason
};

/// Minimizes sum weight * term over the control points [first_free,
/// N - fixed_tail) (all three coordinates). The returned q is the best point
/// seen, even when the backend stops on an error. Reuses its buffers: no
/// allocation in steady state with kLBFGS (libLBFGS allocates its own work
/// arrays on every call). Not thread-safe; one per thread.
class Optimizer {
 public:
  /// @throws ConfigError for an invalid config.
  explicit Optimizer(const SolverConfig& config = {});
  ~Optimizer();
  Optimizer(Optimizer&&) noexcept;
  Optimizer& operator=(Optimizer&&) noexcept;

  const SolverConfig& config() const noexcept { return config_; }
  void set_config(const SolverConfig& config);
  /// Stop minimize() once `budget` (not owned; nullptr = none) expires:
  /// the best point so far is returned with detail "time budget". Applies
  /// to every later call; the budget must outlive them or be reset.
  void set_budget(const CpuBudget* budget) noexcept;

  /// @param q 3 x N control points: start point in, best point out.
  /// @param degree spline degree p >= 1.
  /// @param knot_span dt > 0 [s]. @param start_time t_0 [s].
  /// @param first_free number of leading fixed control points, >= 0.
  /// @param fixed_tail number of trailing fixed control points, >= 0.
  /// Never throws; invalid arguments give kFailed with a detail.
  SolveResult minimize(ControlPoints& q, int degree, double knot_span, double start_time,
                       int first_free, int fixed_tail, const std::vector<WeightedTerm>& terms);

  /// Weighted cost and full gradient (3 x N, zero on fixed points) at q:
  /// the exact function minimize() sees. Allocation-free after warm-up.
  double evaluate(const ControlPoints& q, int degree, double knot_span, double start_time,
                  int first_free, int fixed_tail, const std::vector<WeightedTerm>& terms,
                  ControlPoints& gradient) const;

 private:
  struct Impl;
  SolverConfig config_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vcore::opt
