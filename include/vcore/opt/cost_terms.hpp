#pragma once
/// @file cost_terms.hpp
/// The drone's cost terms of eq. (3) and (6), after EGO-Swarm [14]:
/// smoothness J_s, feasibility J_d, obstacle J_c, reciprocal J_w and a
/// terminal term toward the local goal. Each is a CostTerm with an analytic
/// gradient over the control points; none allocates in steady state.
///
/// Terms hold parameters and (for J_c and J_w) per-solve data set by the
/// caller; evaluate() is const but J_w caches its neighbours' positions, so
/// one term object must not be evaluated from two threads at once.
#include <limits>
#include <vector>

#include "vcore/opt/cost_term.hpp"
#include "vcore/spline/uniform_bspline.hpp"

namespace vcore::opt {

/// J_s (eq. 3 and 6): sum over i of |Delta^r Q_i|^2, the squared r-th
/// differences of the control points (r = 3: jerk control points times
/// dt^3; EGO-Swarm leaves them unscaled by the knot span, and so do we).
class SmoothnessCost final : public CostTerm {
 public:
  /// @param order r in [1, 6]; 3 (jerk) is EGO-Swarm's and the default.
  /// @throws ConfigError naming "SmoothnessCost.order".
  explicit SmoothnessCost(int order = 3);
  const char* name() const noexcept override { return "smoothness"; }
  double evaluate(const SplineView& s, ControlPoints& gradient) const override;
  int order() const noexcept { return order_; }

 private:
  int order_;
  double stencil_[7];
};

/// Per-axis limits of J_d. A limit of +infinity switches that part off.
struct FeasibilityLimits {
  double max_vel = 2.0;    ///< v_max per axis [m/s], > 0
  double max_acc = 3.0;    ///< a_max per axis [m/s^2], > 0
  double max_jerk = std::numeric_limits<double>::infinity();  ///< j_max per axis [m/s^3], > 0; inf = off (EGO-Swarm: off)
  /// @throws ConfigError naming the field ("FeasibilityLimits.max_vel", ...).
  void validate() const;
};

/// J_d (eq. 3 and 6): per axis, a quadratic penalty on how far the control
/// points of the velocity, acceleration and jerk splines,
///   V_i = (Q_{i+1} - Q_i) / dt,  A_i = (V_{i+1} - V_i) / dt,  J_i = (A_{i+1} - A_i) / dt,
/// exceed their limits:  sum (|V_ij| - v_max)^2 dt^-2 + sum (|A_ij| - a_max)^2
/// + sum (|J_ij| - j_max)^2 dt^2  (EGO-Swarm's scaling of the velocity
/// part; the convex-hull property makes the control-point limit a bound on
/// the curve's). Parts above the spline degree are skipped.
class FeasibilityCost final : public CostTerm {
 public:
  explicit FeasibilityCost(const FeasibilityLimits& limits = {});
  const char* name() const noexcept override { return "feasibility"; }
  double evaluate(const SplineView& s, ControlPoints& gradient) const override;
  /// Cheap (no allocation); validates. Used for dynamic speed allocation (eq. 9).
  void set_limits(const FeasibilityLimits& limits);
  const FeasibilityLimits& limits() const noexcept { return limits_; }

 private:
  FeasibilityLimits limits_;
};

/// One {p, v} anchor pair of J_c: p on an obstacle's surface, v the unit
/// direction out of the obstacle (EGO-Planner / EGO-Swarm).
struct Anchor {
  Vec3 p = Vec3::Zero();  ///< point on the (inflated) obstacle surface [m]
  Vec3 v = Vec3::UnitX(); ///< unit vector pointing out of the obstacle
};

/// J_c (eq. 6): for control point Q_i and each of its anchors, d = (Q_i - p).v
/// and c = s_f - d; the penalty is c^3 for 0 < c <= s_f and the C2
/// continuation 3 s_f c^2 - 3 s_f^2 c + s_f^3 for c > s_f (zero for c <= 0).
/// Anchors are set by the front end (LocalPlanner) before each solve.
class ObstacleCost final : public CostTerm {
 public:
  /// @param clearance s_f > 0 [m] (EGO-Swarm: 0.5).
  explicit ObstacleCost(double clearance = 0.5);
  const char* name() const noexcept override { return "obstacle"; }
  double evaluate(const SplineView& s, ControlPoints& gradient) const override;

  /// s_f [m], > 0; @throws ConfigError "ObstacleCost.clearance".
  void set_clearance(double clearance);
  double clearance() const noexcept { return clearance_; }

  /// Drop every anchor and size for n control points (keeps capacity).
  void reset(int num_control_points);
  void add_anchor(int i, const Anchor& a);
  void clear_anchors(int i);
  int num_control_points() const noexcept { return static_cast<int>(anchors_.size()); }
  const std::vector<Anchor>& anchors(int i) const { return anchors_[static_cast<std::size_t>(i)]; }
  int total_anchors() const noexcept;

  /// The penalty of one signed distance d (for tests and diagnostics).
  static double penalty(double d, double clearance, double* derivative_wrt_d = nullptr) noexcept;

 private:
  double clearance_;
  std::vector<std::vector<Anchor>> anchors_;
  int used_ = 0;
};

/// Another drone's broadcast trajectory (on the shared clock).
struct Neighbour {
  DroneId id = 0;
  spline::UniformBSpline trajectory;
  /// Extra distance kept from this neighbour [m], >= 0, added to J_w's
  /// clearance C and to the conflict distance: the agent's allowance for a
  /// trajectory it has not heard confirmed for a while (docs/integration.md).
  double margin = 0.0;
};

/// J_w (eq. 6, "spatiotemporal intersections" [14]): control point Q_i is
/// compared with every neighbour's position at the same global time
/// t_i = control_point_time(i) (clamped to the neighbour's domain). The
/// distance is ellipsoidal, d = sqrt(dx^2 + dy^2 + (dz / z_scale)^2), and
/// the penalty (C_k - d)^2 for d < C_k (C_k = C + the neighbour's margin;
/// C: swarm clearance, centre to centre).
/// Only control points in the first `check_fraction` of the trajectory are
/// checked (EGO-Swarm: 2/3).
class ReciprocalCost final : public CostTerm {
 public:
  struct Config {
    double clearance = 1.0;  ///< C, centre-to-centre [m], > 0
    double z_scale = 2.0;    ///< vertical semi-axis ratio of the ellipsoid, > 0 (EGO-Swarm: 2)
    double check_fraction = 2.0 / 3.0;  ///< fraction of control points checked, in (0, 1]
    void validate() const;
  };
  explicit ReciprocalCost(const Config& config);
  ReciprocalCost() : ReciprocalCost(Config{}) {}
  const char* name() const noexcept override { return "reciprocal"; }
  double evaluate(const SplineView& s, ControlPoints& gradient) const override;

  void set_config(const Config& c);
  const Config& config() const noexcept { return config_; }
  /// The neighbours (not owned; must outlive the solve; nullptr = none).
  /// Call again whenever their trajectories change (it drops the cache).
  void set_neighbours(const std::vector<Neighbour>* neighbours);

 private:
  Config config_;
  const std::vector<Neighbour>* neighbours_ = nullptr;
  // Cache of neighbour positions at the control-point times (they do not
  // change during one solve).
  mutable ControlPoints cache_;
  mutable double cache_t0_ = std::numeric_limits<double>::quiet_NaN(), cache_dt_ = 0.0;
  mutable int cache_n_ = -1, cache_p_ = -1;
  mutable const std::vector<Neighbour>* cache_owner_ = nullptr;
  /// Per neighbour: the box of its cached positions (z divided by
  /// z_scale); a neighbour whose box stays C away from the control points'
  /// box adds nothing and is skipped. The neighbours not skipped this
  /// evaluation, in order.
  mutable std::vector<Vec3> box_lo_, box_hi_;
  mutable std::vector<int> active_;
};

/// Floor and ceiling: per control point, the quadratic penalty e^2 of how far
/// its z is below z_min + margin or above z_max - margin (e > 0), so the
/// curve (inside the convex hull of its control points) keeps between the
/// altitude limits with room to spare. Limits of +-infinity switch a side off.
class AltitudeCost final : public CostTerm {
 public:
  struct Limits {
    double z_min = -std::numeric_limits<double>::infinity();  ///< floor [m]
    double z_max = std::numeric_limits<double>::infinity();   ///< ceiling [m], > z_min
    double margin = 0.3;  ///< penalty starts this far inside the limits [m], finite and >= 0
    /// @throws ConfigError naming "AltitudeCost.z_min" / ".z_max" / ".margin".
    void validate() const;
  };
  AltitudeCost() = default;
  explicit AltitudeCost(const Limits& l) { set_limits(l); }
  const char* name() const noexcept override { return "altitude"; }
  double evaluate(const SplineView& s, ControlPoints& gradient) const override;
  void set_limits(const Limits& l);
  const Limits& limits() const noexcept { return limits_; }

 private:
  Limits limits_;
};

/// Terminal term: w_p |P(t_end) - g|^2 + w_v |V(t_end) - g_v|^2 + w_a |A(t_end)|^2,
/// pulling the spline's end toward the local goal (EGO-Swarm keeps the end
/// free and pulls it this way). Weights are relative; the optimizer's
/// WeightedTerm weight scales the whole term.
class TerminalCost final : public CostTerm {
 public:
  struct Target {
    Vec3 position = Vec3::Zero();  ///< g [m]
    Vec3 velocity = Vec3::Zero();  ///< g_v [m/s]
    double position_weight = 1.0;  ///< w_p >= 0
    double velocity_weight = 0.0;  ///< w_v >= 0 (0: end velocity free)
    double acceleration_weight = 0.0;  ///< w_a >= 0
  };
  TerminalCost() = default;
  explicit TerminalCost(const Target& t) { set_target(t); }
  const char* name() const noexcept override { return "terminal"; }
  double evaluate(const SplineView& s, ControlPoints& gradient) const override;
  /// @throws ConfigError for non-finite values or negative weights.
  void set_target(const Target& t);
  const Target& target() const noexcept { return target_; }

 private:
  Target target_;
};

}  // namespace vcore::opt
