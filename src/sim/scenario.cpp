// Step 2 of loading a scenario: validate() checks every value of a Scenario
// (step 1, YAML to a Scenario, is scenario_yaml.cpp); plus the error type,
// line lookup and the command-line overrides.
#include "vcore/sim/scenario.hpp"

#include <cmath>
#include <sstream>

#include "vcore/agent/policy.hpp"
#include "vcore/core/error.hpp"
#include "vcore/sim/world.hpp"

namespace vcore::sim {

namespace {

std::string format_error(const std::string& file, int line, const std::string& field,
                         const std::string& message) {
  std::string s = file;
  if (line > 0) s += ":" + std::to_string(line);
  s += ": ";
  if (!field.empty()) s += field + ": ";
  return s + message;
}

std::string num(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

}  // namespace

ScenarioError::ScenarioError(std::string file, int line, std::string field, std::string message)
    : Error(format_error(file, line, field, message)),
      file_(std::move(file)),
      line_(line),
      field_(std::move(field)),
      message_(std::move(message)) {}

int Scenario::line_of(const std::string& field) const {
  std::string f = field;
  while (!f.empty()) {
    auto it = lines.find(f);
    if (it != lines.end()) return it->second;
    const auto cut = f.find_last_of(".[");
    if (cut == std::string::npos) break;
    f = f.substr(0, cut);
  }
  return 0;
}

void Scenario::fail(const std::string& field, const std::string& message) const {
  throw ScenarioError(file, line_of(field), field, message);
}

const char* to_string(FaultSpec::Kind k) noexcept {
  switch (k) {
    case FaultSpec::Kind::kSilent: return "silent";
    case FaultSpec::Kind::kDown: return "down";
  }
  return "?";
}

namespace {

/// The value checks of one scenario, each naming its field at its line.
struct Checker {
  const Scenario& s;

  void positive(double v, const std::string& field, const std::string& name, const std::string& why = "") const {
    if (!(std::isfinite(v) && v > 0)) s.fail(field, name + " " + num(v) + " must be > 0" + why);
  }
  void non_negative(double v, const std::string& field, const std::string& name) const {
    if (!(std::isfinite(v) && v >= 0)) s.fail(field, name + " " + num(v) + " must be >= 0");
  }
  void in_range(double v, double lo, double hi, const std::string& field, const std::string& name,
                const std::string& range) const {
    if (!(v >= lo && v <= hi)) s.fail(field, name + " " + num(v) + " must be in " + range);
  }
  /// "path[i]" when the file gave a list there, else "path".
  std::string element(const std::string& path, std::size_t i) const {
    const std::string e = path + "[" + std::to_string(i) + "]";
    return s.lines.count(e) ? e : path;
  }

  void top() const {
    if (s.trials < 1) s.fail("trials", "trials " + std::to_string(s.trials) + " must be >= 1");
    positive(s.time_limit, "time_limit", "time_limit");
  }

  void world() const {
    const Box3& b = s.world.bounds;
    for (int i = 0; i < 3; ++i)
      if (!(std::isfinite(b.min()[i]) && std::isfinite(b.max()[i]) && b.min()[i] < b.max()[i]))
        s.fail("world.bounds.min[" + std::to_string(i) + "]",
               "bounds min " + num(b.min()[i]) + " must be below max " + num(b.max()[i]));
    for (std::size_t k = 0; k < s.world.obstacles.size(); ++k) {
      const ObstacleSpec& o = s.world.obstacles[k];
      const std::string path = "world.obstacles[" + std::to_string(k) + "]";
      if (o.type == ObstacleSpec::Type::kCylinder) {
        positive(o.radius, path + ".radius", "radius");
        positive(o.height, path + ".height", "height");
      } else {
        for (int i = 0; i < 3; ++i) positive(o.size[i], path + ".size[" + std::to_string(i) + "]", "size");
      }
      for (int i = 0; i < 3; ++i) non_negative(o.jitter[i], path + ".jitter[" + std::to_string(i) + "]", "jitter");
    }
    for (std::size_t k = 0; k < s.world.generators.size(); ++k) {
      const ForestSpec& f = s.world.generators[k];
      const std::string path = "world.generators[" + std::to_string(k) + "]";
      const std::string rp = path + ".region";
      for (int i = 0; i < 2; ++i)
        if (!(f.region_min[i] < f.region_max[i]))
          s.fail(rp + ".min[" + std::to_string(i) + "]",
                 "region min " + num(f.region_min[i]) + " must be below max " + num(f.region_max[i]));
      if (f.count < 0 || f.count > 100000)
        s.fail(path + ".count", "count " + std::to_string(f.count) + " must be in [0, 100000]");
      positive(f.radius_min, path + ".radius", "radius");
      if (!(f.radius_min <= f.radius_max))
        s.fail(path + ".radius",
               "radius range [" + num(f.radius_min) + ", " + num(f.radius_max) + "] must have lo <= hi");
      positive(f.height, path + ".height", "height");
      non_negative(f.min_gap, path + ".min_gap", "min_gap");
      non_negative(f.keep_clear, path + ".keep_clear", "keep_clear");
    }
  }

  void swarm() const {
    const int n = s.swarm.size();
    if (n < 1) s.fail("swarm.start", "the swarm needs at least one drone (N = 0)");
    if (static_cast<int>(s.swarm.goals.size()) != n)
      s.fail("swarm.goals", "expected one goal per drone: " + std::to_string(n) + " starts but " +
                                std::to_string(s.swarm.goals.size()) + " goals");
    if (static_cast<int>(s.swarm.max_speed.size()) != n)
      s.fail("swarm.max_speed", "expected one max_speed per drone");
    for (int i = 0; i < n; ++i)
      positive(s.swarm.max_speed[i], element("swarm.max_speed", i), "max_speed");
    positive(s.swarm.max_acc, "swarm.max_acc", "max_acc");
    positive(s.swarm.body_radius, "swarm.body_radius", "body_radius");
    positive(s.core.speed, "core.speed", "speed");
    positive(s.core.radius_margin, "core.radius_margin", "radius_margin",
             " (R = xi_max + radius_margin must be above xi_max)");
  }

  void sensor() const {
    const double fov[2] = {s.sensor.fov_h_deg, s.sensor.fov_v_deg};
    for (int i = 0; i < 2; ++i)
      if (!(fov[i] > 0 && fov[i] < 180))
        s.fail("sensor.fov_deg[" + std::to_string(i) + "]", "field of view " + num(fov[i]) + " deg must be in (0, 180)");
    positive(s.sensor.range, "sensor.range", "range");
    positive(s.sensor.rate_hz, "sensor.rate_hz", "rate_hz");
    in_range(s.sensor.ray_spacing_cells, 0.25, 50, "sensor.ray_spacing_cells", "ray_spacing_cells", "[0.25, 50]");
    in_range(s.sensor.yaw_look_ahead_s, 0, 5, "sensor.yaw_look_ahead_s", "yaw_look_ahead_s", "[0, 5]");
  }

  void comms() const {
    non_negative(s.comms.clock_skew_ms, "comms.clock_skew_ms", "clock_skew_ms");
    non_negative(s.comms.latency_ms, "comms.latency_ms", "latency_ms");
    in_range(s.comms.drop_rate, 0, 1, "comms.drop_rate", "drop_rate", "[0, 1]");
    if (s.comms.range_m) positive(*s.comms.range_m, "comms.range_m", "range_m");
  }

  void faults() const {
    const int n = s.swarm.size();
    for (std::size_t i = 0; i < s.faults.size(); ++i) {
      const FaultSpec& f = s.faults[i];
      const std::string path = "faults[" + std::to_string(i) + "]";
      if (f.drone < 0) s.fail(path + ".drone", "drone " + std::to_string(f.drone) + " must be a drone index >= 0");
      if (f.drone >= n)
        s.fail(path + ".drone", "drone " + std::to_string(f.drone) + " is not in the swarm (0 .. " +
                                    std::to_string(n - 1) + ")");
      if (!std::isfinite(f.at) || f.at < 0) s.fail(path + ".at", "at " + num(f.at) + " must be finite and >= 0");
      for (std::size_t j = 0; j < i; ++j)
        if (s.faults[j].drone == f.drone)
          s.fail(path + ".drone", "drone " + std::to_string(f.drone) + " already has a fault (faults[" +
                                      std::to_string(j) + "])");
    }
  }

  void planner() const {
    const LambdaSpec& L = s.planner.lambda;
    const std::pair<const char*, double> terms[] = {
        {"smooth", L.smooth}, {"feasibility", L.feasibility}, {"collision", L.collision}, {"swarm", L.swarm}, {"core", L.core}};
    for (const auto& [key, w] : terms)
      if (!(std::isfinite(w) && w >= 0))
        s.fail(std::string("planner.lambda.") + key, "weight " + num(w) + " must be >= 0");
    const PlannerSpec& p = s.planner;
    positive(p.large_obstacle_delta, "planner.large_obstacle_delta", "large_obstacle_delta");
    positive(p.deviation_tau, "planner.deviation_tau", "deviation_tau");
    positive(p.check_horizon, "planner.check_horizon", "check_horizon");
    non_negative(p.speed_allocation_start, "planner.speed_allocation_start", "speed_allocation_start");
    if (!(std::isfinite(p.time_budget_ms) && p.time_budget_ms > 0))
      s.fail("planner.time_budget_ms", "time_budget_ms " + num(p.time_budget_ms) + " must be finite and > 0");
    if (p.budget_clock != "work" && p.budget_clock != "cpu")
      s.fail("planner.budget_clock", "unknown budget clock '" + p.budget_clock + "' (allowed: work, cpu)");
    agent::AgentPolicy policy;
    for (const auto& [name, v] : p.policy) {
      for (const agent::PolicyField& f : agent::policy_fields()) {
        if (name != f.name) continue;
        const std::string why = agent::policy_value_error(f, v);
        if (!why.empty()) s.fail("planner.policy." + name, name + " " + num(v) + " " + why);
      }
      agent::set_policy_field(policy, name, v);
    }
    try {
      policy.validate();  // what is left: bounds between fields
    } catch (const ConfigError& e) {
      const std::string field = e.field().substr(e.field().find('.') + 1);
      const std::string what = e.what();
      s.fail("planner.policy." + field, field + " " + what.substr(what.find(": ") + 2));
    }
    if (!(s.sim.dt > 0 && s.sim.dt <= 0.1)) s.fail("sim.dt", "dt " + num(s.sim.dt) + " must be in (0, 0.1] s");
    non_negative(s.sim.tracking_lag, "sim.tracking_lag", "tracking_lag");
  }
};

}  // namespace

void validate(const Scenario& s) {
  // Each field's value, in the order of the file format; then the rules
  // across fields.
  const Checker c{s};
  c.top();
  c.world();
  c.swarm();
  c.sensor();
  c.comms();
  c.faults();
  c.planner();
  const int n = s.swarm.size();
  const double r = s.swarm.body_radius;
  const std::string goal_field = s.swarm.goal_offset ? "swarm.goal_offset" : "swarm.goals";
  auto goal_name = [&](int i) {
    return s.swarm.goal_offset ? goal_field : goal_field + "[" + std::to_string(i) + "]";
  };
  auto pt = [](const Vec3& p) { return "(" + num(p.x()) + ", " + num(p.y()) + ", " + num(p.z()) + ")"; };

  // Fixed obstacles at their jitter-free position.
  World fixed(s.world.bounds);
  std::vector<int> obstacle_index;
  for (const ObstacleSpec& o : s.world.obstacles) {
    if (o.type == ObstacleSpec::Type::kCylinder)
      fixed.add(Cylinder{o.center.head<2>(), o.radius, o.height});
    else
      fixed.add(Box{o.center, o.size, o.yaw_deg * M_PI / 180.0});
  }
  for (int i = 0; i < n; ++i) {
    const std::string sf = "swarm.start[" + std::to_string(i) + "]";
    const Vec3& p = s.swarm.start[i];
    if (!s.world.bounds.contains(p)) s.fail(sf, "start " + pt(p) + " lies outside world.bounds");
    const Vec3& g = s.swarm.goals[i];
    if (!s.world.bounds.contains(g))
      s.fail(goal_name(i), "goal of drone " + std::to_string(i) + " " + pt(g) + " lies outside world.bounds");
    const double ds = fixed.distance(p);
    if (ds < r)
      s.fail(sf, "start " + pt(p) + " is inside an obstacle (clearance " + num(ds) +
                     " m < body_radius " + num(r) + " m)");
    const double dg = fixed.distance(g);
    if (dg < r)
      s.fail(goal_name(i), "goal of drone " + std::to_string(i) + " " + pt(g) +
                               " is inside an obstacle (clearance " + num(dg) + " m < body_radius " +
                               num(r) + " m)");
    for (int j = 0; j < i; ++j) {
      const double d = (s.swarm.start[j] - p).norm();
      if (d < 2 * r)
        s.fail(sf, "starts of drones " + std::to_string(j) + " and " + std::to_string(i) + " are " +
                       num(d) + " m apart, closer than 2 body radii (" + num(2 * r) + " m)");
    }
  }
}

void apply_overrides(Scenario& s, const Overrides& o) {
  const std::string cl = "<command line>";
  if (o.trials) {
    if (*o.trials < 1) throw ScenarioError(cl, 0, "--trials", "trials " + std::to_string(*o.trials) + " must be >= 1");
    s.trials = *o.trials;
  }
  if (o.seed) s.seed = *o.seed;
  if (o.method) {
    if (o.method->empty()) throw ScenarioError(cl, 0, "--method", "method name is empty");
    s.method = *o.method;
  }
  if (o.speed) {
    const double v = *o.speed;
    if (!(std::isfinite(v) && v > 0)) throw ScenarioError(cl, 0, "--speed", "speed " + num(v) + " must be > 0");
    s.swarm.max_speed.assign(s.swarm.start.size(), v);
    s.core.speed = v;
    s.core.speed_given = true;
  }
}

}  // namespace vcore::sim
