#include "vcore/sim/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <ostream>
#include <string>
#include <utility>

#include "vcore/core/error.hpp"

namespace vcore::sim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------------------
// Sampling of an executed series (piecewise linear, held outside its range)
// ---------------------------------------------------------------------------

/// Index k of the segment [t_k, t_{k+1}] that holds t (requires size >= 2 and t inside).
std::size_t segment_of(const std::vector<double>& ts, double t) {
  auto it = std::upper_bound(ts.begin(), ts.end(), t);
  std::size_t k = static_cast<std::size_t>(it - ts.begin());
  k = (k == 0) ? 0 : k - 1;
  return std::min(k, ts.size() - 2);
}

Vec3 position_at(const DroneSeries& s, double t) {
  if (s.t.size() == 1 || t <= s.t.front()) return s.position.front();
  if (t >= s.t.back()) return s.position.back();
  const std::size_t k = segment_of(s.t, t);
  const double span = s.t[k + 1] - s.t[k];
  if (!(span > 0.0)) return s.position[k + 1];
  const double a = (t - s.t[k]) / span;
  return (1.0 - a) * s.position[k] + a * s.position[k + 1];
}

/// Velocity at t; zero outside the record (the drone holds its last position).
Vec3 velocity_at(const DroneSeries& s, double t) {
  if (s.t.size() == 1 || t < s.t.front() || t > s.t.back()) return Vec3::Zero();
  const std::size_t k = segment_of(s.t, t);
  const double span = s.t[k + 1] - s.t[k];
  if (!s.velocity.empty()) {
    if (!(span > 0.0)) return s.velocity[k + 1];
    const double a = std::clamp((t - s.t[k]) / span, 0.0, 1.0);
    return (1.0 - a) * s.velocity[k] + a * s.velocity[k + 1];
  }
  if (!(span > 0.0)) return Vec3::Zero();
  return (s.position[k + 1] - s.position[k]) / span;
}

void validate_series(const DroneSeries& s, const std::string& name) {
  if (s.t.empty()) throw InvalidArgument(name + ".t: empty series");
  if (s.position.size() != s.t.size())
    throw InvalidArgument(name + ".position: size " + std::to_string(s.position.size()) +
                          " != t size " + std::to_string(s.t.size()));
  if (!s.velocity.empty() && s.velocity.size() != s.t.size())
    throw InvalidArgument(name + ".velocity: size " + std::to_string(s.velocity.size()) +
                          " != t size " + std::to_string(s.t.size()) + " (leave it empty or fill every step)");
  for (std::size_t k = 0; k < s.t.size(); ++k) {
    if (!std::isfinite(s.t[k])) throw InvalidArgument(name + ".t[" + std::to_string(k) + "]: not finite");
    if (k > 0 && s.t[k] < s.t[k - 1])
      throw InvalidArgument(name + ".t[" + std::to_string(k) + "]: time decreases");
    if (!s.position[k].allFinite())
      throw InvalidArgument(name + ".position[" + std::to_string(k) + "]: not finite");
    if (!s.velocity.empty() && !s.velocity[k].allFinite())
      throw InvalidArgument(name + ".velocity[" + std::to_string(k) + "]: not finite");
  }
}

void validate_record(const TrialRecord& r) {
  if (r.drones.empty()) throw InvalidArgument("TrialRecord.drones: no drone");
  const std::size_t n = r.drones.size();
  for (std::size_t i = 0; i < n; ++i) validate_series(r.drones[i], "TrialRecord.drones[" + std::to_string(i) + "]");
  if (r.goals.size() != n)
    throw InvalidArgument("TrialRecord.goals: " + std::to_string(r.goals.size()) + " goals for " +
                          std::to_string(n) + " drones");
  if (r.formation_offsets.size() != n)
    throw InvalidArgument("TrialRecord.formation_offsets: " + std::to_string(r.formation_offsets.size()) +
                          " offsets for " + std::to_string(n) + " drones");
  for (std::size_t i = 0; i < n; ++i) {
    if (!r.goals[i].allFinite()) throw InvalidArgument("TrialRecord.goals[" + std::to_string(i) + "]: not finite");
    if (!r.formation_offsets[i].allFinite())
      throw InvalidArgument("TrialRecord.formation_offsets[" + std::to_string(i) + "]: not finite");
  }
  if (!(std::isfinite(r.time_limit) && r.time_limit > 0.0))
    throw InvalidArgument("TrialRecord.time_limit: " + detail::to_text(r.time_limit) + " (must be > 0)");
  if (!(std::isfinite(r.goal_tolerance) && r.goal_tolerance > 0.0))
    throw InvalidArgument("TrialRecord.goal_tolerance: " + detail::to_text(r.goal_tolerance) + " (must be > 0)");
  if (!std::isfinite(r.start_time)) throw InvalidArgument("TrialRecord.start_time: not finite");
  if (!r.actual_core.t.empty()) validate_series(r.actual_core, "TrialRecord.actual_core");
}

// ---------------------------------------------------------------------------
// Goal arrival: time intervals a drone spends inside its goal ball
// ---------------------------------------------------------------------------

using Interval = std::pair<double, double>;  // [enter, leave], leave = +inf when still inside at the end

/// Parameter interval s in [0,1] where |a + s d| <= r; false when empty.
bool ball_hits(const Vec3& a, const Vec3& d, double r, double& s0, double& s1) {
  const double dd = d.squaredNorm();
  const double c = a.squaredNorm() - r * r;
  if (dd <= 0.0) {
    if (c > 0.0) return false;
    s0 = 0.0;
    s1 = 1.0;
    return true;
  }
  const double b = a.dot(d);
  const double disc = b * b - dd * c;
  if (disc < 0.0) return false;
  const double sq = std::sqrt(disc);
  s0 = std::max(0.0, (-b - sq) / dd);
  s1 = std::min(1.0, (-b + sq) / dd);
  return s0 <= s1;
}

std::vector<Interval> inside_intervals(const DroneSeries& s, const Vec3& goal, double tol) {
  std::vector<Interval> out;
  auto add = [&out](double a, double b) {
    if (!out.empty() && a <= out.back().second) {
      out.back().second = std::max(out.back().second, b);
    } else {
      out.emplace_back(a, b);
    }
  };
  const std::size_t m = s.t.size();
  if (m == 1) {
    if ((s.position[0] - goal).norm() <= tol) add(s.t[0], kInf);
    return out;
  }
  for (std::size_t k = 0; k + 1 < m; ++k) {
    const Vec3 a = s.position[k] - goal;
    const Vec3 d = s.position[k + 1] - s.position[k];
    double s0, s1;
    if (!ball_hits(a, d, tol, s0, s1)) continue;
    const double span = s.t[k + 1] - s.t[k];
    add(s.t[k] + s0 * span, s.t[k] + s1 * span);
  }
  if (!out.empty() && (s.position.back() - goal).norm() <= tol && out.back().second >= s.t.back())
    out.back().second = kInf;  // held at the last sample: stays inside
  return out;
}

std::vector<Interval> intersect(const std::vector<Interval>& x, const std::vector<Interval>& y) {
  std::vector<Interval> out;
  std::size_t i = 0, j = 0;
  while (i < x.size() && j < y.size()) {
    const double a = std::max(x[i].first, y[j].first);
    const double b = std::min(x[i].second, y[j].second);
    if (a <= b) out.emplace_back(a, b);
    if (x[i].second < y[j].second) ++i; else ++j;
  }
  return out;
}

// ---------------------------------------------------------------------------
// Direction of the reference core's motion on a time grid (eq. 7, 15: u)
// ---------------------------------------------------------------------------

/// u(t_n) = c'(t_n) / |c'(t_n)|; at rest the last nonzero direction, before
/// the first motion the first one. All zero when the core never moves.
/// Unit directions of a core's velocities (see compute_metrics): the last
/// nonzero direction while at rest, the first one before it moves.
Vec3List directions_of(const Vec3List& vel, double rest_speed, bool& any) {
  Vec3List u(vel.size(), Vec3::Zero());
  any = false;
  std::vector<std::size_t> pending;
  Vec3 last = Vec3::Zero();
  for (std::size_t n = 0; n < vel.size(); ++n) {
    const Vec3 v = vel[n];
    const double sp = v.norm();
    if (sp > rest_speed) {
      last = v / sp;
      if (!any) {
        for (std::size_t p : pending) u[p] = last;
        pending.clear();
      }
      any = true;
      u[n] = last;
    } else if (any) {
      u[n] = last;
    } else {
      pending.push_back(n);
    }
  }
  return u;
}

Vec3List core_directions(const spline::UniformBSpline& core, const std::vector<double>& ts, double rest_speed,
                         bool& any) {
  Vec3List v(ts.size());
  for (std::size_t n = 0; n < ts.size(); ++n) v[n] = core.velocity(ts[n]);
  return directions_of(v, rest_speed, any);
}

std::vector<double> grid(double t0, double t1, double h) {
  std::vector<double> ts;
  if (!(t1 >= t0)) return ts;
  const auto m = static_cast<std::size_t>(std::floor((t1 - t0) / h + 1e-9)) + 1;
  ts.reserve(m);
  for (std::size_t n = 0; n < m; ++n) ts.push_back(t0 + static_cast<double>(n) * h);
  return ts;
}

/// Signed deviation u . (p_des - p) or, when the core never moves, |p_des - p|.
double along(const Vec3& u, bool has_u, const Vec3& des, const Vec3& p) {
  return has_u ? u.dot(des - p) : (des - p).norm();
}

double mean_of(const std::vector<double>& v) {
  double s = 0.0;
  int c = 0;
  for (double x : v)
    if (std::isfinite(x)) {
      s += x;
      ++c;
    }
  return c > 0 ? s / c : kNaN;
}

}  // namespace

// ---------------------------------------------------------------------------

const char* to_string(Failure f) noexcept {
  switch (f) {
    case Failure::kNone: return "none";
    case Failure::kObstacleCollision: return "obstacle_collision";
    case Failure::kDroneCollision: return "drone_collision";
    case Failure::kOutOfBounds: return "out_of_bounds";
    case Failure::kTimeout: return "timeout";
    case Failure::kPlannerError: return "planner_error";
  }
  return "unknown";
}

std::ostream& operator<<(std::ostream& os, Failure f) { return os << to_string(f); }

Failure failure_from_string(const std::string& name) {
  for (Failure f : {Failure::kNone, Failure::kObstacleCollision, Failure::kDroneCollision, Failure::kOutOfBounds,
                    Failure::kTimeout, Failure::kPlannerError})
    if (name == to_string(f)) return f;
  throw InvalidArgument("unknown failure reason '" + name + "'");
}

void MetricsConfig::validate() const {
  require(std::isfinite(sample_rate_hz) && sample_rate_hz > 0.0, "MetricsConfig.sample_rate_hz", sample_rate_hz,
          "must be > 0");
  require(std::isfinite(rest_speed) && rest_speed >= 0.0, "MetricsConfig.rest_speed", rest_speed, "must be >= 0");
}

TrialMetrics compute_metrics(const TrialRecord& r, const MetricsConfig& config) {
  config.validate();
  validate_record(r);
  const std::size_t n = r.drones.size();
  const double h = 1.0 / config.sample_rate_hz;

  TrialMetrics m;
  m.trial = r.trial;
  m.seed = r.seed;
  m.method = r.method;
  m.speed = r.speed;
  m.num_drones = static_cast<int>(n);
  m.min_obstacle_clearance = r.min_obstacle_clearance;
  m.min_inter_drone_distance = r.min_inter_drone_distance;
  m.replan_ms = r.replan_ms;
  m.solution_ms = r.solution_ms;
  m.solution_wall_ms = r.solution_wall_ms;
  m.solution_chain_ms = r.solution_chain_ms;
  m.solution_latency_s = r.solution_latency_s;
  m.core_replans = r.core_replans;
  m.failed_replans = r.failed_replans;
  m.faults = r.faults;
  m.clock_offsets = r.clock_offsets;
  m.counters = r.counters;
  // Faulted drones are exempt from the goal condition and from the figures
  // of the swarm that flew on (traj_length, traj_time, max_stall_s, e_dev).
  std::vector<bool> exempt(n, false);
  for (const TrialFault& f : r.faults)
    if (f.drone >= 0 && static_cast<std::size_t>(f.drone) < n) exempt[static_cast<std::size_t>(f.drone)] = true;
  std::size_t counted = 0;
  for (std::size_t i = 0; i < n; ++i) counted += exempt[i] ? 0 : 1;

  // traj_length: executed path length, mean over drones.
  double len_sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (exempt[i]) continue;
    const DroneSeries& s = r.drones[i];
    double len = 0.0;
    for (std::size_t k = 1; k < s.position.size(); ++k) len += (s.position[k] - s.position[k - 1]).norm();
    len_sum += len;
  }
  m.traj_length = counted > 0 ? len_sum / static_cast<double>(counted) : kNaN;

  // traj_time: first instant all drones are inside their goal balls at once.
  m.arrival_time.assign(n, kNaN);
  std::vector<Interval> all;
  bool first = true;
  for (std::size_t i = 0; i < n; ++i) {
    const std::vector<Interval> in = inside_intervals(r.drones[i], r.goals[i], r.goal_tolerance);
    if (!in.empty()) m.arrival_time[i] = in.front().first - r.start_time;
    if (exempt[i]) continue;
    all = first ? in : intersect(all, in);
    first = false;
  }
  if (!all.empty()) m.traj_time = all.front().first - r.start_time;
  if (counted == 0) m.traj_time = 0.0;  // nobody had to arrive

  // max_stall_s: longest run of samples below kStallSpeed before arrival.
  for (std::size_t i = 0; i < n; ++i) {
    if (exempt[i]) continue;
    const DroneSeries& ds = r.drones[i];
    const double until = std::isfinite(m.arrival_time[i]) ? m.arrival_time[i] + r.start_time
                                                          : std::numeric_limits<double>::infinity();
    double run_start = kNaN;
    for (std::size_t k = 0; k < ds.t.size() && ds.t[k] <= until; ++k) {
      double v;
      if (!ds.velocity.empty()) v = ds.velocity[k].norm();
      else if (k + 1 < ds.t.size() && ds.t[k + 1] > ds.t[k])
        v = (ds.position[k + 1] - ds.position[k]).norm() / (ds.t[k + 1] - ds.t[k]);
      else if (k > 0 && ds.t[k] > ds.t[k - 1])
        v = (ds.position[k] - ds.position[k - 1]).norm() / (ds.t[k] - ds.t[k - 1]);
      else v = 0.0;
      if (v < kStallSpeed) {
        if (std::isnan(run_start)) run_start = ds.t[k];
        m.max_stall_s = std::max(m.max_stall_s, ds.t[k] - run_start);
      } else {
        run_start = kNaN;
      }
    }
  }

  // success and failure: a recorded failure overrides; else not arrived in time = timeout.
  m.failure = r.failure;
  m.failure_time = r.failure_time;
  m.failure_detail = r.failure_detail;
  const bool arrived = std::isfinite(m.traj_time) && m.traj_time <= r.time_limit;
  if (m.failure == Failure::kNone && !arrived) {
    m.failure = Failure::kTimeout;
    m.failure_time = r.start_time + r.time_limit;
    if (m.failure_detail.empty()) {
      int missing = 0;
      for (std::size_t i = 0; i < n; ++i)
        missing += (exempt[i] || (std::isfinite(m.arrival_time[i]) && m.arrival_time[i] <= r.time_limit)) ? 0 : 1;
      m.failure_detail = std::isfinite(m.traj_time)
                             ? "all drones at their goals only at t = " + detail::to_text(m.traj_time) + " s"
                             : std::to_string(missing) + " drone(s) never reached their goal";
    }
  }
  m.success = (m.failure == Failure::kNone);
  m.outcome.assign(n, "not_arrived");
  for (std::size_t i = 0; i < n; ++i)
    if (std::isfinite(m.arrival_time[i]) && m.arrival_time[i] <= r.time_limit) m.outcome[i] = "arrived";
  for (const TrialFault& f : r.faults)
    if (f.kind == "down" && f.drone >= 0 && static_cast<std::size_t>(f.drone) < n &&
        !(m.outcome[static_cast<std::size_t>(f.drone)] == "arrived" &&
          m.arrival_time[static_cast<std::size_t>(f.drone)] + r.start_time <= f.at))
      m.outcome[static_cast<std::size_t>(f.drone)] = "down";
  if (r.failure != Failure::kNone && r.failure != Failure::kTimeout) {
    // The drones the failure event names.
    for (const TrialEvent& e : r.events)
      if (e.kind == to_string(r.failure))
        for (int d : {e.drone, e.other})
          if (d >= 0 && static_cast<std::size_t>(d) < n) m.outcome[static_cast<std::size_t>(d)] = to_string(r.failure);
  }

  // e_dev (eq. 15) and e_dev_centroid.
  Vec3 mean_offset = Vec3::Zero();
  for (const Vec3& o : r.formation_offsets) mean_offset += o;
  mean_offset /= static_cast<double>(n);

  const bool has_core = !r.reference_core.empty();
  m.e_dev_per_drone.assign(n, kNaN);
  m.e_dev_centroid_per_drone.assign(n, kNaN);
  if (has_core) {
    const std::vector<double> ts = grid(r.reference_core.start_time(), r.reference_core.end_time(), h);
    bool has_u = false;
    const Vec3List u = core_directions(r.reference_core, ts, config.rest_speed, has_u);
    std::vector<double> sum(n, 0.0), sum_c(n, 0.0);
    Vec3List p(n);
    for (std::size_t k = 0; k < ts.size(); ++k) {
      const Vec3 c = r.reference_core.position(ts[k]);
      Vec3 centroid = Vec3::Zero();
      for (std::size_t i = 0; i < n; ++i) {
        p[i] = position_at(r.drones[i], ts[k]);
        centroid += p[i];
      }
      centroid /= static_cast<double>(n);
      for (std::size_t i = 0; i < n; ++i) {
        sum[i] += std::abs(along(u[k], has_u, c + r.formation_offsets[i], p[i]));
        sum_c[i] += std::abs(along(u[k], has_u, centroid + r.formation_offsets[i] - mean_offset, p[i]));
      }
    }
    const double mm = static_cast<double>(ts.size());
    m.e_dev_samples = static_cast<int>(ts.size());
    double tot = 0.0, tot_c = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      m.e_dev_per_drone[i] = sum[i] / mm;
      m.e_dev_centroid_per_drone[i] = sum_c[i] / mm;
      if (exempt[i]) continue;
      tot += sum[i];
      tot_c += sum_c[i];
    }
    m.e_dev = counted > 0 ? tot / (mm * static_cast<double>(counted)) : kNaN;
    m.e_dev_centroid = counted > 0 ? tot_c / (mm * static_cast<double>(counted)) : kNaN;
  }

  // e_dev_core: eq. 15 against the core the swarm agreed at each moment
  // (the actual core; the reference core for a method without one, held
  // at its end), from the start until the last drone without a fault
  // arrived (or its record ended).
  m.e_dev_core_per_drone.assign(n, kNaN);
  const bool has_actual = !r.actual_core.t.empty();
  if ((has_actual || has_core) && counted > 0) {
    double t_last = r.start_time;
    for (std::size_t i = 0; i < n; ++i) {
      if (exempt[i]) continue;
      t_last = std::max(t_last, std::isfinite(m.arrival_time[i]) ? r.start_time + m.arrival_time[i]
                                                                  : r.drones[i].t.back());
    }
    const std::vector<double> ts = grid(r.start_time, t_last, h);
    Vec3List c(ts.size()), v(ts.size());
    for (std::size_t k = 0; k < ts.size(); ++k) {
      if (has_actual) {
        c[k] = position_at(r.actual_core, ts[k]);
        v[k] = (position_at(r.actual_core, ts[k] + 0.5 * h) - position_at(r.actual_core, ts[k] - 0.5 * h)) / h;
      } else {
        const double tc = std::clamp(ts[k], r.reference_core.start_time(), r.reference_core.end_time());
        c[k] = r.reference_core.position(tc);
        v[k] = ts[k] <= r.reference_core.end_time() ? r.reference_core.velocity(tc) : Vec3::Zero();
      }
    }
    bool any = false;
    const Vec3List u = directions_of(v, config.rest_speed, any);
    double tot = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      double sum = 0.0;
      for (std::size_t k = 0; k < ts.size(); ++k)
        sum += std::abs(along(u[k], any, c[k] + r.formation_offsets[i], position_at(r.drones[i], ts[k])));
      m.e_dev_core_per_drone[i] = sum / static_cast<double>(ts.size());
      if (!exempt[i]) tot += sum;
    }
    m.e_dev_core = tot / (static_cast<double>(ts.size()) * static_cast<double>(counted));
    m.e_dev_core_samples = static_cast<int>(ts.size());
  }

  // 10 Hz series over the whole record, for plots.
  TrialSeries& se = m.series;
  double t_end = r.start_time;
  for (const DroneSeries& s : r.drones) t_end = std::max(t_end, s.t.back());
  se.t = grid(r.start_time, t_end, h);
  se.core_end_time = has_core ? r.reference_core.end_time() : kNaN;
  bool has_u = false;
  const Vec3List u = has_core ? core_directions(r.reference_core, se.t, config.rest_speed, has_u)
                              : Vec3List(se.t.size(), Vec3::Zero());
  se.position.assign(n, Vec3List(se.t.size()));
  se.speed.assign(n, std::vector<double>(se.t.size()));
  se.e_dev.assign(n, std::vector<double>(se.t.size(), kNaN));
  se.lag.assign(n, std::vector<double>(se.t.size(), kNaN));
  if (has_core) se.reference_core.resize(se.t.size());
  if (!r.actual_core.t.empty()) se.actual_core.resize(se.t.size());
  for (std::size_t k = 0; k < se.t.size(); ++k) {
    const double t = se.t[k];
    if (has_core) se.reference_core[k] = r.reference_core.position(t);
    if (!r.actual_core.t.empty()) se.actual_core[k] = position_at(r.actual_core, t);
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 p = position_at(r.drones[i], t);
      se.position[i][k] = p;
      se.speed[i][k] = velocity_at(r.drones[i], t).norm();
      if (has_core) {
        const double d = along(u[k], has_u, se.reference_core[k] + r.formation_offsets[i], p);
        se.lag[i][k] = d;
        se.e_dev[i][k] = std::abs(d);
      }
    }
  }
  se.events = r.events;
  se.world = r.world;
  se.goals = r.goals;
  return m;
}

Stats stats_of(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  Stats s;
  s.count = static_cast<int>(v.size());
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  const std::size_t c = v.size();
  s.median = (c % 2 == 1) ? v[c / 2] : 0.5 * (v[c / 2 - 1] + v[c / 2]);
  const auto rank = static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(c)));
  s.p99 = v[std::clamp<std::size_t>(rank, 1, c) - 1];
  s.max = v.back();
  double sum = 0.0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(c);
  return s;
}

Summary aggregate(const std::vector<TrialMetrics>& trials) {
  std::vector<const TrialMetrics*> sorted;
  sorted.reserve(trials.size());
  for (const TrialMetrics& t : trials) sorted.push_back(&t);
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const TrialMetrics* a, const TrialMetrics* b) { return a->trial < b->trial; });

  Summary s;
  s.trials = static_cast<int>(sorted.size());
  if (!sorted.empty()) {
    s.method = sorted.front()->method;
    s.speed = sorted.front()->speed;
  }
  std::vector<double> len, time, edev, edevc, edevcore, clear, dist, replans, latency, replan_ms, solution_ms, solution_wall_ms;
  std::vector<double> stalls, failed_replans;
  std::vector<std::vector<double>> per_drone;
  bool same_n = true;
  int n_drones = -1;
  int counts[6] = {0, 0, 0, 0, 0, 0};
  for (const TrialMetrics* t : sorted) {
    if (std::isfinite(t->min_obstacle_clearance))
      s.worst_obstacle_clearance = std::isfinite(s.worst_obstacle_clearance)
                                       ? std::min(s.worst_obstacle_clearance, t->min_obstacle_clearance)
                                       : t->min_obstacle_clearance;
    if (std::isfinite(t->min_inter_drone_distance))
      s.worst_inter_drone_distance = std::isfinite(s.worst_inter_drone_distance)
                                         ? std::min(s.worst_inter_drone_distance, t->min_inter_drone_distance)
                                         : t->min_inter_drone_distance;
    stalls.push_back(t->max_stall_s);
    failed_replans.push_back(t->failed_replans);
    for (const auto& [name, value] : t->counters) {
      auto it = std::find_if(s.counters.begin(), s.counters.end(), [&, key = name](const auto& c) { return c.first == key; });
      if (it == s.counters.end()) s.counters.emplace_back(name, value);
      else it->second += value;
    }
    if (!t->faults.empty()) {
      for (std::size_t i = 0; i < t->outcome.size(); ++i) {
        bool faulted = false;
        for (const TrialFault& f : t->faults) faulted = faulted || f.drone == static_cast<int>(i);
        if (faulted) continue;
        ++s.unfaulted_drones;
        if (t->outcome[i] == "arrived") ++s.unfaulted_arrived;
      }
    }
    if (!t->success) {
      const int f = static_cast<int>(t->failure == Failure::kNone ? Failure::kPlannerError : t->failure);
      ++counts[f];
      continue;
    }
    ++s.successful;
    len.push_back(t->traj_length);
    time.push_back(t->traj_time);
    edev.push_back(t->e_dev);
    edevc.push_back(t->e_dev_centroid);
    edevcore.push_back(t->e_dev_core);
    clear.push_back(t->min_obstacle_clearance);
    dist.push_back(t->min_inter_drone_distance);
    replans.push_back(t->core_replans);
    latency.push_back(t->solution_latency_s);
    replan_ms.insert(replan_ms.end(), t->replan_ms.begin(), t->replan_ms.end());
    solution_ms.insert(solution_ms.end(), t->solution_ms.begin(), t->solution_ms.end());
    solution_wall_ms.insert(solution_wall_ms.end(), t->solution_wall_ms.begin(), t->solution_wall_ms.end());
    if (n_drones < 0) n_drones = static_cast<int>(t->e_dev_per_drone.size());
    if (static_cast<int>(t->e_dev_per_drone.size()) != n_drones) same_n = false;
    per_drone.push_back(t->e_dev_per_drone);
  }
  s.success_rate = s.trials > 0 ? static_cast<double>(s.successful) / s.trials : 0.0;
  s.traj_length = mean_of(len);
  s.traj_time = mean_of(time);
  s.e_dev = mean_of(edev);
  s.e_dev_centroid = mean_of(edevc);
  s.e_dev_core = mean_of(edevcore);
  s.min_obstacle_clearance = mean_of(clear);
  s.min_inter_drone_distance = mean_of(dist);
  s.core_replans = mean_of(replans);
  s.solution_latency_s = mean_of(latency);
  s.replan_ms = stats_of(std::move(replan_ms));
  s.solution_ms = stats_of(std::move(solution_ms));
  s.solution_wall_ms = stats_of(std::move(solution_wall_ms));
  s.max_stall_s = stats_of(std::move(stalls));
  s.failed_replans = stats_of(std::move(failed_replans));
  if (same_n && n_drones > 0) {
    s.e_dev_per_drone.assign(static_cast<std::size_t>(n_drones), kNaN);
    for (int i = 0; i < n_drones; ++i) {
      std::vector<double> col;
      for (const auto& pd : per_drone) col.push_back(pd[static_cast<std::size_t>(i)]);
      s.e_dev_per_drone[static_cast<std::size_t>(i)] = mean_of(col);
    }
  }
  for (int f = 1; f < 6; ++f)
    if (counts[f] > 0) s.failures.emplace_back(static_cast<Failure>(f), counts[f]);
  return s;
}

}  // namespace vcore::sim
