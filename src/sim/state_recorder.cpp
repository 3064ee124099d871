#include "vcore/sim/state_recorder.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "vcore/core/error.hpp"
#include "vcore/formation/formation_template.hpp"
#include "vcore/sim/runner.hpp"

namespace vcore::sim {

namespace {

bool finite(const Vec3& v) { return v.allFinite(); }

/// Position of a series at t: linear between samples, held outside.
Vec3 sample(const DroneSeries& s, double t) {
  if (t <= s.t.front()) return s.position.front();
  if (t >= s.t.back()) return s.position.back();
  const auto it = std::upper_bound(s.t.begin(), s.t.end(), t);
  const std::size_t k = static_cast<std::size_t>(it - s.t.begin());
  const double a = (t - s.t[k - 1]) / (s.t[k] - s.t[k - 1]);
  return (1.0 - a) * s.position[k - 1] + a * s.position[k];
}

void cut(DroneSeries& s, double t) {
  const Vec3 p = sample(s, t);
  std::size_t k = 0;
  while (k < s.t.size() && s.t[k] < t) ++k;
  const Vec3 v = k < s.velocity.size() ? s.velocity[k] : (s.velocity.empty() ? Vec3::Zero() : s.velocity.back());
  s.t.resize(k);
  s.position.resize(k);
  if (!s.velocity.empty()) s.velocity.resize(k);
  s.t.push_back(t);
  s.position.push_back(p);
  if (!s.velocity.empty()) s.velocity.push_back(v);
}

}  // namespace

StateRecorder::StateRecorder(const Scenario& sc, int trial, const StateRecorderConfig& config)
    : config_(config),
      body_radius_(sc.swarm.body_radius),
      truth_(build_world(sc, sc.seed + static_cast<std::uint64_t>(trial)), sc.swarm.body_radius),
      min_clear_(std::numeric_limits<double>::infinity()) {
  require(config.pair_check_step > 0.0, "StateRecorderConfig.pair_check_step", config.pair_check_step, "must be > 0");
  const int n = sc.swarm.size();
  rec_ = new_trial_record(sc, trial, build_world(sc, sc.seed + static_cast<std::uint64_t>(trial)));
  for (int i = 0; i < n; ++i) {
    rec_.drones[i].t.push_back(0.0);
    rec_.drones[i].position.push_back(sc.swarm.start[i]);
    rec_.drones[i].velocity.push_back(Vec3::Zero());
  }
  last_.resize(n);
}

void StateRecorder::consider(std::optional<Fail>& slot, Fail f) {
  if (!slot || f.t < slot->t) slot = std::move(f);
}

bool StateRecorder::add(const comm::StateMsg& m) {
  if (m.sender < 0 || m.sender >= num_drones()) return false;
  if (!std::isfinite(m.time) || !finite(m.state.position) || !finite(m.state.velocity)) return false;
  DroneSeries& s = rec_.drones[m.sender];
  if (m.time <= s.t.back()) {
    // The first real state may carry t = 0 (or earlier): it replaces the rest sample.
    if (!last_[m.sender] && m.time <= 0.0 && s.t.size() == 1) {
      s.position.back() = m.state.position;
      s.velocity.back() = m.state.velocity;
      last_[m.sender] = m;
      return true;
    }
    return false;
  }
  const Vec3 a = s.position.back();
  const Vec3 b = m.state.position;
  const SegmentCheck c = truth_.check_segment(a, b);
  min_clear_ = std::min(min_clear_, c.min_clearance);
  const int i = m.sender;
  if (c.collides) {
    consider(physical_, Fail{Failure::kObstacleCollision, m.time, i, -1, c.contact_point,
                             "drone " + std::to_string(i) + " hit obstacle " + std::to_string(c.obstacle)});
  } else if (!truth_.segment_in_bounds(a, b)) {
    consider(physical_, Fail{Failure::kOutOfBounds, m.time, i, -1, b, "drone " + std::to_string(i) + " left the bounds"});
  }
  if (i == 0 && core_ && m.time >= next_core_sample_) {
    rec_.actual_core.t.push_back(m.time);
    rec_.actual_core.position.push_back(core_->position(m.time));
    next_core_sample_ = m.time + 0.1;
  }
  s.t.push_back(m.time);
  s.position.push_back(b);
  s.velocity.push_back(m.state.velocity);
  last_[m.sender] = m;
  return true;
}

void StateRecorder::add_core(const comm::CoreTrajectoryMsg& m) {
  if (core_ && m.version < core_version_) return;
  try {
    core_.emplace(m.spline.control_points, m.spline.degree, m.spline.knot_span, m.spline.start_time);
    core_version_ = m.version;
  } catch (const Error&) {
  }
}

void StateRecorder::mark_lost(int drone, double t, const std::string& detail) {
  if (drone < 0 || drone >= num_drones()) return;
  const Vec3 where = rec_.drones[drone].position.back();
  consider(lost_, Fail{Failure::kPlannerError, std::isfinite(t) ? t : 0.0, drone, -1, where,
                       detail.empty() ? "drone " + std::to_string(drone) + " lost" : detail});
}

double StateRecorder::last_time(int drone) const {
  return last_.at(drone) ? last_[drone]->time : kNaN;
}

const comm::StateMsg* StateRecorder::last_state(int drone) const {
  return last_.at(drone) ? &*last_[drone] : nullptr;
}

TrialRecord StateRecorder::finish(std::vector<double> replan_ms, int core_replans) {
  const int n = num_drones();
  // Drone pairs on a common grid (both move at once over each grid step).
  double t_end = 0.0;
  for (const auto& s : rec_.drones) t_end = std::max(t_end, s.t.back());
  double min_pair = std::numeric_limits<double>::infinity();
  const double h = config_.pair_check_step;
  const long steps = static_cast<long>(std::ceil(t_end / h));
  std::vector<Vec3> prev(n), next(n);
  for (int i = 0; i < n; ++i) prev[i] = sample(rec_.drones[i], 0.0);
  for (long k = 1; k <= steps; ++k) {
    const double t = std::min(t_end, k * h);
    for (int i = 0; i < n; ++i) next[i] = sample(rec_.drones[i], t);
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) {
        const double d = synchronous_distance(prev[i], next[i], prev[j], next[j]);
        min_pair = std::min(min_pair, d);
        if (d < 2.0 * body_radius_ && (!physical_ || t < physical_->t))
          physical_ = Fail{Failure::kDroneCollision, t, i, j, next[i],
                           "drones " + std::to_string(i) + " and " + std::to_string(j)};
      }
    std::swap(prev, next);
  }
  std::optional<Fail> first = physical_;
  if (lost_ && (!first || lost_->t < first->t)) first = lost_;
  if (first) {
    rec_.failure = first->failure;
    rec_.failure_time = first->t;
    rec_.failure_detail = first->detail;
    rec_.events.push_back(TrialEvent{first->t, first->drone, first->other, first->where, to_string(first->failure)});
  }
  if (physical_)
    for (auto& s : rec_.drones) cut(s, physical_->t);
  rec_.min_obstacle_clearance = min_clear_;
  rec_.min_inter_drone_distance = min_pair;
  rec_.replan_ms = std::move(replan_ms);
  rec_.core_replans = core_replans;
  return rec_;
}

}  // namespace vcore::sim
