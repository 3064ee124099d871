#include "vcore/formation/core_planner.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <ostream>
#include <string>

#include "vcore/core/error.hpp"
#include "vcore/opt/cost_terms.hpp"
#include "vcore/spline/fit.hpp"

namespace vcore::formation {

const char* to_string(CorePlanStatus s) noexcept {
  switch (s) {
    case CorePlanStatus::kRefined: return "refined";
    case CorePlanStatus::kFitOnly: return "fit_only";
    case CorePlanStatus::kRefineFailed: return "refine_failed";
    case CorePlanStatus::kRefineRejected: return "refine_rejected";
  }
  return "?";
}

std::ostream& operator<<(std::ostream& os, CorePlanStatus s) { return os << to_string(s); }

const char* to_string(CoreGuess g) noexcept {
  switch (g) {
    case CoreGuess::kControlPolygon: return "control_polygon";
    case CoreGuess::kFitWaypoints: return "fit_waypoints";
  }
  return "?";
}

void CoreConfig::validate() const {
  require(std::isfinite(speed) && speed > 0.0, "CoreConfig.speed", speed, "must be finite and > 0");
  require(std::isfinite(max_acc) && max_acc > 0.0, "CoreConfig.max_acc", max_acc, "must be finite and > 0");
  require(!std::isnan(max_jerk) && max_jerk > 0.0, "CoreConfig.max_jerk", max_jerk, "must be > 0 (infinity = off)");
  require(degree >= 2 && degree <= 7, "CoreConfig.degree", degree, "must be in [2, 7]");
  require(std::isfinite(lambda_s) && lambda_s >= 0.0, "CoreConfig.lambda_s", lambda_s, "must be finite and >= 0");
  require(std::isfinite(lambda_d) && lambda_d >= 0.0, "CoreConfig.lambda_d", lambda_d, "must be finite and >= 0");
  require(std::isfinite(control_point_spacing) && control_point_spacing > 0.0, "CoreConfig.control_point_spacing",
          control_point_spacing, "must be finite and > 0");
  require(std::isfinite(guess_acc_fraction) && guess_acc_fraction > 0.0 && guess_acc_fraction <= 1.0,
          "CoreConfig.guess_acc_fraction", guess_acc_fraction, "must be in (0, 1]");
  require(std::isfinite(corner_acc_fraction) && corner_acc_fraction > 0.0 && corner_acc_fraction <= 1.0,
          "CoreConfig.corner_acc_fraction", corner_acc_fraction, "must be in (0, 1]");
  require(std::isfinite(speed_tolerance) && speed_tolerance >= 0.0, "CoreConfig.speed_tolerance", speed_tolerance,
          "must be finite and >= 0");
  solver.validate();
}

namespace {

constexpr double kTinyLength = 1e-9;  // m
constexpr double kDegree = 3.14159265358979323846 / 180.0;

/// Arc-length parameterised polyline (consecutive duplicates dropped).
class Polyline {
 public:
  explicit Polyline(const Vec3List& pts) {
    for (const Vec3& x : pts)
      if (pts_.empty() || (x - pts_.back()).norm() > kTinyLength) pts_.push_back(x);
    cum_.assign(pts_.size(), 0.0);
    for (std::size_t i = 1; i < pts_.size(); ++i) cum_[i] = cum_[i - 1] + (pts_[i] - pts_[i - 1]).norm();
  }
  double length() const { return cum_.back(); }
  int num_legs() const { return static_cast<int>(pts_.size()) - 1; }
  double leg_length(int k) const { return cum_[k + 1] - cum_[k]; }
  Vec3 leg_direction(int k) const { return (pts_[k + 1] - pts_[k]).normalized(); }
  Vec3 at(double s) const {
    if (s <= 0.0 || pts_.size() == 1) return pts_.front();
    if (s >= length()) return pts_.back();
    const auto it = std::upper_bound(cum_.begin(), cum_.end(), s);
    const std::size_t i = static_cast<std::size_t>(it - cum_.begin());  // cum_[i-1] <= s < cum_[i]
    const double seg = cum_[i] - cum_[i - 1];
    const double x = seg > 0.0 ? (s - cum_[i - 1]) / seg : 0.0;
    return pts_[i - 1] + x * (pts_[i] - pts_[i - 1]);
  }
  /// Unit direction of the first leg (zero if none).
  Vec3 first_direction() const { return num_legs() > 0 ? leg_direction(0) : Vec3::Zero(); }

 private:
  Vec3List pts_;
  std::vector<double> cum_;
};

/// Trapezoidal speed profile of one leg of length L from speed u to speed w,
/// cruising at most at vc, accelerating and braking at a (harder only when
/// the boundary speeds leave no other choice).
struct Leg {
  double L = 0, u = 0, w = 0, vp = 0, a_acc = 1, a_dec = 1, t1 = 0, t2 = 0, T = 0, s1 = 0, s2 = 0;
  Leg(double length, double u_, double w_, double vc, double a) : L(length), u(u_), w(w_) {
    a_acc = a_dec = a;
    if (L <= kTinyLength) return;
    if (u * u - w * w >= 2.0 * a * L) {  // must brake all the way
      vp = u;
      a_dec = (u * u - w * w) / (2.0 * L);
    } else if (w * w - u * u >= 2.0 * a * L) {  // must accelerate all the way
      vp = w;
      a_acc = (w * w - u * u) / (2.0 * L);
    } else {
      vp = std::min(vc, std::sqrt(a * L + 0.5 * (u * u + w * w)));
      vp = std::max({vp, u, w});
    }
    if (vp <= 0.0) return;
    t1 = vp > u ? (vp - u) / a_acc : 0.0;
    s1 = vp > u ? (vp * vp - u * u) / (2.0 * a_acc) : 0.0;
    const double s_dec = vp > w ? (vp * vp - w * w) / (2.0 * a_dec) : 0.0;
    s2 = std::max(s1, L - s_dec);
    t2 = t1 + (s2 - s1) / vp;
    T = t2 + (vp > w ? (vp - w) / a_dec : 0.0);
  }
  double at(double t) const {
    if (t <= 0.0) return 0.0;
    if (t < t1) return u * t + 0.5 * a_acc * t * t;
    if (t < t2) return s1 + vp * (t - t1);
    if (t < T) {
      const double x = t - t2;
      return std::min(L, s2 + vp * x - 0.5 * a_dec * x * x);
    }
    return L;
  }
};

/// Speed profile along the whole polyline: from v0 to rest, at most vc,
/// with a speed limit at every corner so that the control polygon's
/// acceleration there stays near a_corner (see plan_core).
class Profile {
 public:
  Profile(const Polyline& line, double v0, double vc, double a, double a_corner, double dt_nominal) {
    const int n = line.num_legs();
    if (n <= 0) return;
    std::vector<double> v(static_cast<std::size_t>(n) + 1, vc);
    // Corner limit: Greville points ds = v dt apart around a corner of unit
    // directions d_in, d_out have second difference v dt |d_out - d_in|, an
    // acceleration v |d_out - d_in| / dt.
    for (int k = 1; k < n; ++k) {
      const double turn = (line.leg_direction(k) - line.leg_direction(k - 1)).norm();
      if (turn > 1e-9) v[k] = std::min(vc, a_corner * dt_nominal / turn);
    }
    v[0] = std::clamp(v0, 0.0, vc);
    v[n] = 0.0;
    for (int k = 1; k <= n; ++k) v[k] = std::min(v[k], std::sqrt(v[k - 1] * v[k - 1] + 2.0 * a * line.leg_length(k - 1)));
    for (int k = n - 1; k >= 1; --k) v[k] = std::min(v[k], std::sqrt(v[k + 1] * v[k + 1] + 2.0 * a * line.leg_length(k)));
    double t = 0.0, s = 0.0;
    for (int k = 0; k < n; ++k) {
      legs_.emplace_back(line.leg_length(k), v[k], v[k + 1], vc, a);
      t_start_.push_back(t);
      s_start_.push_back(s);
      t += legs_.back().T;
      s += line.leg_length(k);
    }
    T_ = t;
    S_ = s;
  }
  double duration() const { return T_; }
  double at(double t) const {
    if (legs_.empty() || t <= 0.0) return 0.0;
    if (t >= T_) return S_;
    const auto it = std::upper_bound(t_start_.begin(), t_start_.end(), t);
    const std::size_t k = static_cast<std::size_t>(it - t_start_.begin()) - 1;
    return s_start_[k] + legs_[k].at(t - t_start_[k]);
  }

 private:
  std::vector<Leg> legs_;
  std::vector<double> t_start_, s_start_;
  double T_ = 0.0, S_ = 0.0;
};

/// First p control points from the start state (derivatives 0..p-1 at the
/// start depend only on them; orders above 2 are set to zero).
void impose_start(ControlPoints& q, int p, double dt, const Vec3& pos, const Vec3& vel, const Vec3& acc) {
  Eigen::MatrixXd B(p, p);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(p, 3);
  double w[spline::kMaxDegree + 1];
  for (int r = 0; r < p; ++r) {
    spline::UniformBSpline::basis(p, 0.0, r, dt, w);
    for (int j = 0; j < p; ++j) B(r, j) = w[j];
  }
  rhs.row(0) = pos.transpose();
  if (p > 1) rhs.row(1) = vel.transpose();
  if (p > 2) rhs.row(2) = acc.transpose();
  const Eigen::MatrixXd x = B.fullPivLu().solve(rhs);
  for (int j = 0; j < p; ++j) q.col(j) = x.row(j).transpose();
}

void impose_goal(ControlPoints& q, int p, const Vec3& goal) {
  const int n = static_cast<int>(q.cols());
  for (int j = n - p; j < n; ++j) q.col(j) = goal;
}

double speed_bound(const ControlPoints& q, double dt) {
  double v = 0.0;
  for (int i = 0; i + 1 < q.cols(); ++i) v = std::max(v, (q.col(i + 1) - q.col(i)).norm());
  return v / dt;
}

double acc_bound(const ControlPoints& q, double dt) {
  double a = 0.0;
  for (int i = 0; i + 2 < q.cols(); ++i) a = std::max(a, (q.col(i + 2) - 2.0 * q.col(i + 1) + q.col(i)).norm());
  return a / (dt * dt);
}

void require_finite(const Vec3& v, const std::string& field) {
  if (!v.allFinite()) throw ConfigError(field, "must be finite");
}

}  // namespace

CorePlanResult plan_core(const CoreRequest& req, const CoreConfig& c) {
  c.validate();
  require_finite(req.start, "CoreRequest.start");
  require_finite(req.goal, "CoreRequest.goal");
  if (req.start_velocity) require_finite(*req.start_velocity, "CoreRequest.start_velocity");
  if (req.start_acceleration) require_finite(*req.start_acceleration, "CoreRequest.start_acceleration");
  for (std::size_t i = 0; i < req.via.size(); ++i)
    require_finite(req.via[i], "CoreRequest.via[" + std::to_string(i) + "]");
  require(std::isfinite(req.start_time), "CoreRequest.start_time", req.start_time, "must be finite");

  const int p = c.degree;
  CorePlanResult res;

  // Start state; a start speed above the core speed is cut to it, a start
  // acceleration above max_acc to max_acc (the start block is imposed
  // exactly, so a limit it breaks could never be met by stretching dt).
  Vec3 v0 = req.start_velocity.value_or(Vec3::Zero());
  if (v0.norm() > c.speed) v0 *= c.speed / v0.norm();
  Vec3 a0 = req.start_acceleration.value_or(Vec3::Zero());
  if (a0.norm() > c.max_acc) a0 *= c.max_acc / a0.norm();
  const bool start_at_rest = v0.isZero(0.0) && a0.isZero(0.0);

  Vec3List pts;
  pts.reserve(req.via.size() + 3);
  pts.push_back(req.start);
  // A moving start that must turn (a re-plan toward g_c): lead in along the
  // current velocity for the braking distance (at most half the first leg),
  // so the turn becomes a corner of the polyline with its speed limit.
  const Vec3 first_target = req.via.empty() ? req.goal : req.via.front();
  const double first_leg = (first_target - req.start).norm();
  if (v0.norm() > 1e-6 && first_leg > kTinyLength &&
      v0.normalized().dot((first_target - req.start) / first_leg) < std::cos(10.0 * kDegree)) {
    // At least as far as the start block reaches ((p+1)/2 spans at v0), so
    // the turn happens on the polyline and not between the exact start
    // block and the first guess point.
    const double brake = v0.squaredNorm() / (2.0 * c.guess_acc_fraction * c.max_acc);
    const double block = v0.norm() * (c.control_point_spacing / c.speed) * 0.5 * (p + 1);
    pts.push_back(req.start + v0.normalized() * std::min(std::max(brake, block), 0.5 * first_leg));
  }
  for (const Vec3& v : req.via) pts.push_back(v);
  pts.push_back(req.goal);
  const Polyline line(pts);
  res.path_length = line.length();

  // (1) trapezoidal guess. With a start at rest the profile is delayed by
  // D = (p - 1) / 2 knot spans so that the first p control points (at
  // Greville times <= D dt) all sit at the start; it is done D spans before
  // the end so that the last p sit at the goal.
  const double v0_along = std::max(0.0, v0.dot(line.first_direction()));
  const double dt_nominal = c.control_point_spacing / c.speed;
  const Profile prof(line, v0_along, c.speed, c.guess_acc_fraction * c.max_acc, c.corner_acc_fraction * c.max_acc,
                     dt_nominal);
  res.guess_duration = prof.duration();
  const double D = 0.5 * (p - 1);
  const double dwell_spans = start_at_rest ? 2.0 * D : D;
  int K = 2 * p;
  double dt = dt_nominal;
  if (prof.duration() > 0.0) {
    K = std::max(2 * p, static_cast<int>(std::ceil(prof.duration() / dt_nominal + dwell_spans - 1e-9)));
    dt = prof.duration() / (K - dwell_spans);
  }
  const double delay = start_at_rest ? D * dt : 0.0;
  ControlPoints q;
  if (c.guess == CoreGuess::kFitWaypoints) {
    Vec3List wps(static_cast<std::size_t>(K) + 1);
    for (int k = 0; k <= K; ++k) wps[static_cast<std::size_t>(k)] = line.at(prof.at(k * dt - delay));
    spline::FitConfig fc;
    fc.degree = p;
    fc.knot_span = dt;
    fc.start_time = req.start_time;
    fc.start_velocity = v0;
    fc.start_acceleration = a0;
    fc.end_velocity = Vec3::Zero();
    fc.end_acceleration = Vec3::Zero();
    q = spline::fit_waypoints(wps, fc).control_points();
  } else {
    // Control point i sits on the profile at its Greville time (the
    // control-point time): consecutive points are at most speed * dt apart
    // along the polyline, so the speed bound holds by construction on
    // straight legs (corners can still raise the acceleration bound).
    q.resize(3, K + p);
    for (int i = 0; i < K + p; ++i) q.col(i) = line.at(prof.at((i - D) * dt - delay));
  }

  // (2) exact boundary blocks.
  impose_start(q, p, dt, req.start, v0, a0);
  impose_goal(q, p, req.goal);

  // (4) as a function: stretch dt until the speed / acceleration bounds hold.
  const double v_lim = c.speed * (1.0 + c.speed_tolerance);
  const double a_lim = c.max_acc * (1.0 + c.speed_tolerance);
  const auto guarantee = [&](ControlPoints& qq, double& dtt, bool& exact) {
    exact = true;
    double last_factor = std::numeric_limits<double>::infinity();
    for (int iter = 0; iter < 6; ++iter) {
      const double vb = speed_bound(qq, dtt), ab = acc_bound(qq, dtt);
      if (vb <= v_lim && ab <= a_lim) return;
      const double factor = std::max({1.0, vb / c.speed, std::sqrt(ab / c.max_acc)});
      // Re-solving the start block must converge (the factor shrink); when
      // it does not, the start block itself breaks the bounds: stop here
      // and let the final stretch (no re-solve) meet them.
      if (factor > 0.9 * last_factor) break;
      last_factor = factor;
      dtt *= factor * (1.0 + 1e-9);
      if (!start_at_rest) impose_start(qq, p, dtt, req.start, v0, a0);  // keep the start state exact
    }
    // The re-solved start block may still exceed: final stretch, no re-solve.
    const double vb = speed_bound(qq, dtt), ab = acc_bound(qq, dtt);
    if (vb > v_lim || ab > a_lim) {
      dtt *= std::max({1.0, vb / c.speed, std::sqrt(ab / c.max_acc)}) * (1.0 + 1e-9);
      if (!start_at_rest) exact = false;
    }
  };
  const double dt_guess = dt;
  ControlPoints q_guess = q;
  double dt_final = dt;
  guarantee(q_guess, dt_final, res.start_state_exact);

  // (3) eq. 3 refinement with the 2p boundary points fixed; kept only when
  // it does not make the core slower after step 4.
  res.status = CorePlanStatus::kFitOnly;
  if (c.refine && q.cols() > 2 * p) {
    opt::SmoothnessCost smooth(3);
    opt::FeasibilityLimits lim;
    lim.max_vel = c.speed;
    lim.max_acc = c.max_acc;
    lim.max_jerk = c.max_jerk;
    opt::FeasibilityCost feas(lim);
    const std::vector<opt::WeightedTerm> terms{{c.lambda_s, &smooth}, {c.lambda_d, &feas}};
    opt::Optimizer solver(c.solver);
    ControlPoints refined = q;
    res.solve = solver.minimize(refined, p, dt, req.start_time, p, p, terms);
    if (res.solve.status == opt::SolveStatus::kFailed || !refined.allFinite()) {
      res.status = CorePlanStatus::kRefineFailed;
    } else {
      double dt_refined = dt;
      bool exact = true;
      guarantee(refined, dt_refined, exact);
      if (dt_refined <= dt_final * (1.0 + 1e-6)) {
        q_guess = std::move(refined);
        dt_final = dt_refined;
        res.start_state_exact = exact;
        res.status = CorePlanStatus::kRefined;
      } else {
        res.status = CorePlanStatus::kRefineRejected;
      }
    }
  }
  q = std::move(q_guess);
  dt = dt_final;
  res.time_scale = dt / dt_guess;
  res.max_speed_bound = speed_bound(q, dt);
  res.max_acc_bound = acc_bound(q, dt);
  res.trajectory = spline::UniformBSpline(std::move(q), p, dt, req.start_time);
  return res;
}

spline::UniformBSpline plan_core(const CoreRequest& request) { return plan_core(request, CoreConfig{}).trajectory; }

}  // namespace vcore::formation
