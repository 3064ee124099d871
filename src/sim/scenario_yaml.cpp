// Step 1 of loading a scenario: YAML to a Scenario (types, shapes, required
// fields, unknown keys, lines). The values are checked by validate()
// (scenario.cpp).
#include "vcore/sim/scenario.hpp"

#include "vcore/agent/agent.hpp"

// yaml-cpp 0.7's node/impl.h trips GCC 12's -Wdangling-pointer (a false
// positive in the library header, instantiated here).
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 12
#pragma GCC diagnostic ignored "-Wdangling-pointer"
#endif
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <set>
#include <sstream>


namespace vcore::sim {

namespace {

/// Parsing context: file name and the path -> line table being filled.
struct Parser {
  std::string file;
  std::map<std::string, int>& lines;

  [[noreturn]] void fail(int line, const std::string& field, const std::string& msg) const {
    throw ScenarioError(file, line, field, msg);
  }

  static int line_of(const YAML::Node& n) { return n.Mark().line + 1; }

  /// A node that must be a mapping, with only `allowed` keys (each once).
  /// Records the line of every key as path.key. Returns key -> (key line).
  void check_map(const YAML::Node& n, int line, const std::string& path,
                 const std::vector<const char*>& allowed) const {
    if (!n.IsMap()) fail(line, path, "expected a mapping (key: value pairs)");
    std::set<std::string> seen;
    for (auto it = n.begin(); it != n.end(); ++it) {
      // A copy: `it->first` lives in the iterator's temporary value (binding a
      // reference to it was a stack-use-after-scope under ASan).
      const YAML::Node k = it->first;
      const int kl = line_of(k);
      if (!k.IsScalar()) fail(kl, path, "a key must be a plain name");
      const std::string key = k.Scalar();
      const std::string sub = path.empty() ? key : path + "." + key;
      bool ok = false;
      for (const char* a : allowed) ok = ok || key == a;
      if (!ok) {
        std::string list;
        for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        fail(kl, sub, "unknown key '" + key + "' (allowed here: " + list + ")");
      }
      if (!seen.insert(key).second) fail(kl, sub, "duplicate key '" + key + "'");
      lines[sub] = kl;
    }
  }

  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

  /// The value of `key` in map `n` if present and not null.
  static std::optional<YAML::Node> child(const YAML::Node& n, const char* key) {
    for (auto it = n.begin(); it != n.end(); ++it) {
      if (it->first.IsScalar() && it->first.Scalar() == key) {
        if (it->second.IsNull()) return std::nullopt;
        return it->second;
      }
    }
    return std::nullopt;
  }

  int key_line(const std::string& path) const {
    auto it = lines.find(path);
    return it == lines.end() ? 0 : it->second;
  }

  double to_double(const YAML::Node& v, int line, const std::string& path) const {
    if (!v.IsScalar()) fail(line, path, "expected a number");
    double d = 0;
    try {
      d = v.as<double>();
    } catch (const YAML::Exception&) {
      fail(line, path, "expected a number, got '" + v.Scalar() + "'");
    }
    if (!std::isfinite(d)) fail(line, path, "expected a finite number, got '" + v.Scalar() + "'");
    return d;
  }

  long long to_int(const YAML::Node& v, int line, const std::string& path) const {
    if (!v.IsScalar()) fail(line, path, "expected an integer");
    try {
      return v.as<long long>();
    } catch (const YAML::Exception&) {
      fail(line, path, "expected an integer, got '" + v.Scalar() + "'");
    }
  }

  bool to_bool(const YAML::Node& v, int line, const std::string& path) const {
    if (!v.IsScalar()) fail(line, path, "expected true or false");
    try {
      return v.as<bool>();
    } catch (const YAML::Exception&) {
      fail(line, path, "expected true or false, got '" + v.Scalar() + "'");
    }
  }

  std::string to_string(const YAML::Node& v, int line, const std::string& path) const {
    if (!v.IsScalar()) fail(line, path, "expected a text value");
    return v.Scalar();
  }

  /// A sequence of exactly `n` numbers.
  Eigen::VectorXd to_vec(const YAML::Node& v, int line, const std::string& path, int n) const {
    if (!v.IsSequence())
      fail(line, path, "expected a list of " + std::to_string(n) + " numbers");
    if (static_cast<int>(v.size()) != n)
      fail(line, path, "expected " + std::to_string(n) + " numbers, got " + std::to_string(v.size()));
    Eigen::VectorXd out(n);
    for (int i = 0; i < n; ++i) {
      const std::string sub = path + "[" + std::to_string(i) + "]";
      const int l = line_of(v[i]);
      lines[sub] = l;
      out[i] = to_double(v[i], l, sub);
    }
    return out;
  }

  // --- optional field readers: leave `out` untouched when absent ---------
  bool opt_double(const YAML::Node& m, const std::string& path, const char* key, double& out) const {
    auto v = child(m, key);
    if (!v) return false;
    const std::string sub = join(path, key);
    out = to_double(*v, key_line(sub), sub);
    return true;
  }
  bool opt_bool(const YAML::Node& m, const std::string& path, const char* key, bool& out) const {
    auto v = child(m, key);
    if (!v) return false;
    const std::string sub = join(path, key);
    out = to_bool(*v, key_line(sub), sub);
    return true;
  }

  void check(bool ok, const std::string& path, const std::string& msg) const {
    if (!ok) fail(key_line(path), path, msg);
  }
};

Vec3 as3(const Eigen::VectorXd& v) { return Vec3(v[0], v[1], v[2]); }
Vec2 as2(const Eigen::VectorXd& v) { return Vec2(v[0], v[1]); }

void parse_bounds(const Parser& P, const YAML::Node& n, const std::string& path, Box3& out) {
  P.check_map(n, P.key_line(path), path, {"min", "max"});
  auto mn = Parser::child(n, "min");
  auto mx = Parser::child(n, "max");
  if (!mn) P.fail(P.key_line(path), path + ".min", "missing required field 'min'");
  if (!mx) P.fail(P.key_line(path), path + ".max", "missing required field 'max'");
  const Vec3 lo = as3(P.to_vec(*mn, P.key_line(path + ".min"), path + ".min", 3));
  const Vec3 hi = as3(P.to_vec(*mx, P.key_line(path + ".max"), path + ".max", 3));
  out = Box3(lo, hi);
}

ObstacleSpec parse_obstacle(const Parser& P, const YAML::Node& n, int line, const std::string& path) {
  if (!n.IsMap()) P.fail(line, path, "expected a mapping with 'type: cylinder' or 'type: box'");
  auto t = Parser::child(n, "type");
  if (!t) P.fail(line, path + ".type", "missing required field 'type' (cylinder | box)");
  const std::string type = P.to_string(*t, Parser::line_of(*t), path + ".type");
  ObstacleSpec o;
  o.line = line;
  if (type == "cylinder") {
    o.type = ObstacleSpec::Type::kCylinder;
    P.check_map(n, line, path, {"type", "center", "radius", "height", "jitter"});
    auto c = Parser::child(n, "center");
    if (!c) P.fail(line, path + ".center", "missing required field 'center' ([x, y])");
    const Vec2 c2 = as2(P.to_vec(*c, P.key_line(path + ".center"), path + ".center", 2));
    o.center = Vec3(c2.x(), c2.y(), 0.0);
    if (!P.opt_double(n, path, "radius", o.radius))
      P.fail(line, path + ".radius", "missing required field 'radius'");
    P.opt_double(n, path, "height", o.height);
    if (auto j = Parser::child(n, "jitter")) {
      const Vec2 j2 = as2(P.to_vec(*j, P.key_line(path + ".jitter"), path + ".jitter", 2));
      o.jitter = Vec3(j2.x(), j2.y(), 0.0);
    }
  } else if (type == "box") {
    o.type = ObstacleSpec::Type::kBox;
    P.check_map(n, line, path, {"type", "center", "size", "yaw_deg", "jitter"});
    auto c = Parser::child(n, "center");
    if (!c) P.fail(line, path + ".center", "missing required field 'center' ([x, y, z])");
    o.center = as3(P.to_vec(*c, P.key_line(path + ".center"), path + ".center", 3));
    auto s = Parser::child(n, "size");
    if (!s) P.fail(line, path + ".size", "missing required field 'size' ([sx, sy, sz])");
    o.size = as3(P.to_vec(*s, P.key_line(path + ".size"), path + ".size", 3));
    o.height = o.size.z();
    P.opt_double(n, path, "yaw_deg", o.yaw_deg);
    if (auto j = Parser::child(n, "jitter"))
      o.jitter = as3(P.to_vec(*j, P.key_line(path + ".jitter"), path + ".jitter", 3));
  } else {
    P.fail(Parser::line_of(*t), path + ".type", "unknown obstacle type '" + type + "' (cylinder | box)");
  }
  return o;
}

ForestSpec parse_generator(const Parser& P, const YAML::Node& n, int line, const std::string& path) {
  if (!n.IsMap()) P.fail(line, path, "expected a mapping with 'type: forest'");
  auto t = Parser::child(n, "type");
  if (!t) P.fail(line, path + ".type", "missing required field 'type' (forest)");
  const std::string type = P.to_string(*t, Parser::line_of(*t), path + ".type");
  if (type != "forest")
    P.fail(Parser::line_of(*t), path + ".type", "unknown generator type '" + type + "' (forest)");
  P.check_map(n, line, path, {"type", "region", "count", "radius", "height", "min_gap", "keep_clear"});
  ForestSpec f;
  f.line = line;
  auto r = Parser::child(n, "region");
  if (!r) P.fail(line, path + ".region", "missing required field 'region' ({min: [x, y], max: [x, y]})");
  const std::string rp = path + ".region";
  P.check_map(*r, P.key_line(rp), rp, {"min", "max"});
  auto mn = Parser::child(*r, "min");
  auto mx = Parser::child(*r, "max");
  if (!mn) P.fail(P.key_line(rp), rp + ".min", "missing required field 'min'");
  if (!mx) P.fail(P.key_line(rp), rp + ".max", "missing required field 'max'");
  f.region_min = as2(P.to_vec(*mn, P.key_line(rp + ".min"), rp + ".min", 2));
  f.region_max = as2(P.to_vec(*mx, P.key_line(rp + ".max"), rp + ".max", 2));
  auto c = Parser::child(n, "count");
  if (!c) P.fail(line, path + ".count", "missing required field 'count'");
  const long long count = P.to_int(*c, P.key_line(path + ".count"), path + ".count");
  P.check(count >= 0 && count <= 100000, path + ".count",
          "count " + std::to_string(count) + " must be in [0, 100000]");
  f.count = static_cast<int>(count);
  if (auto rad = Parser::child(n, "radius")) {
    const std::string sp = path + ".radius";
    if (rad->IsScalar()) {  // (extension) a fixed radius
      f.radius_min = f.radius_max = P.to_double(*rad, P.key_line(sp), sp);
    } else {
      const Vec2 rr = as2(P.to_vec(*rad, P.key_line(sp), sp, 2));
      f.radius_min = rr[0];
      f.radius_max = rr[1];
    }
  }
  P.opt_double(n, path, "height", f.height);
  P.opt_double(n, path, "min_gap", f.min_gap);
  P.opt_double(n, path, "keep_clear", f.keep_clear);
  return f;
}

Vec3List parse_points(const Parser& P, const YAML::Node& n, const std::string& path) {
  const int line = P.key_line(path);
  if (!n.IsSequence()) P.fail(line, path, "expected a list of [x, y, z] rows");
  Vec3List out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string sub = path + "[" + std::to_string(i) + "]";
    const int l = Parser::line_of(n[i]);
    P.lines[sub] = l;
    out.push_back(as3(P.to_vec(n[i], l, sub, 3)));
  }
  return out;
}

Scenario parse_root(const YAML::Node& root, const std::string& file_name) {
  Scenario s;
  s.file = file_name;
  {
    std::string base = file_name;
    const auto slash = base.find_last_of("/\\");
    if (slash != std::string::npos) base = base.substr(slash + 1);
    const auto dot = base.find_last_of('.');
    if (dot != std::string::npos && dot > 0) base = base.substr(0, dot);
    s.name = base;
  }
  Parser P{file_name, s.lines};
  if (!root.IsDefined() || root.IsNull()) P.fail(0, "", "empty scenario (world and swarm are required)");
  P.check_map(root, Parser::line_of(root), "",
              {"name", "seed", "trials", "method", "time_limit", "world", "swarm", "core", "sensor",
               "comms", "faults", "planner", "sim"});

  if (auto v = Parser::child(root, "name")) s.name = P.to_string(*v, P.key_line("name"), "name");
  if (auto v = Parser::child(root, "seed")) {
    const long long seed = P.to_int(*v, P.key_line("seed"), "seed");
    P.check(seed >= 0, "seed", "seed " + std::to_string(seed) + " must be >= 0");
    s.seed = static_cast<std::uint64_t>(seed);
  }
  if (auto v = Parser::child(root, "trials")) {
    const long long t = P.to_int(*v, P.key_line("trials"), "trials");
    // Range of the type here; trials >= 1 is validate()'s.
    P.check(t >= 0 && t <= 1000000, "trials", "trials " + std::to_string(t) + " must be in [1, 1000000]");
    s.trials = static_cast<int>(t);
  }
  if (auto v = Parser::child(root, "method")) s.method = P.to_string(*v, P.key_line("method"), "method");
  P.opt_double(root, "", "time_limit", s.time_limit);

  // world -------------------------------------------------------------------
  auto world = Parser::child(root, "world");
  if (!world) P.fail(Parser::line_of(root), "world", "missing required field 'world'");
  P.check_map(*world, P.key_line("world"), "world", {"bounds", "obstacles", "generators"});
  auto bounds = Parser::child(*world, "bounds");
  if (!bounds) P.fail(P.key_line("world"), "world.bounds", "missing required field 'bounds'");
  parse_bounds(P, *bounds, "world.bounds", s.world.bounds);
  if (auto obs = Parser::child(*world, "obstacles")) {
    if (!obs->IsSequence()) P.fail(P.key_line("world.obstacles"), "world.obstacles", "expected a list");
    for (std::size_t i = 0; i < obs->size(); ++i) {
      const std::string sub = "world.obstacles[" + std::to_string(i) + "]";
      const int l = Parser::line_of((*obs)[i]);
      s.lines[sub] = l;
      s.world.obstacles.push_back(parse_obstacle(P, (*obs)[i], l, sub));
    }
  }
  if (auto gen = Parser::child(*world, "generators")) {
    if (!gen->IsSequence()) P.fail(P.key_line("world.generators"), "world.generators", "expected a list");
    for (std::size_t i = 0; i < gen->size(); ++i) {
      const std::string sub = "world.generators[" + std::to_string(i) + "]";
      const int l = Parser::line_of((*gen)[i]);
      s.lines[sub] = l;
      s.world.generators.push_back(parse_generator(P, (*gen)[i], l, sub));
    }
  }

  // swarm -------------------------------------------------------------------
  auto swarm = Parser::child(root, "swarm");
  if (!swarm) P.fail(Parser::line_of(root), "swarm", "missing required field 'swarm'");
  P.check_map(*swarm, P.key_line("swarm"), "swarm",
              {"start", "goal_offset", "goals", "max_speed", "max_acc", "body_radius"});
  auto start = Parser::child(*swarm, "start");
  if (!start) P.fail(P.key_line("swarm"), "swarm.start", "missing required field 'start'");
  s.swarm.start = parse_points(P, *start, "swarm.start");
  const int n = s.swarm.size();
  auto off = Parser::child(*swarm, "goal_offset");
  auto goals = Parser::child(*swarm, "goals");
  if (off && goals)
    P.fail(P.key_line("swarm.goals"), "swarm.goals", "give either goal_offset or goals, not both");
  if (!off && !goals)
    P.fail(P.key_line("swarm"), "swarm.goal_offset", "missing required field 'goal_offset' (or 'goals')");
  if (off) {
    s.swarm.goal_offset = as3(P.to_vec(*off, P.key_line("swarm.goal_offset"), "swarm.goal_offset", 3));
    for (const Vec3& p : s.swarm.start) s.swarm.goals.push_back(p + *s.swarm.goal_offset);
  } else {
    s.swarm.goals = parse_points(P, *goals, "swarm.goals");
  }
  s.swarm.max_speed.assign(n, 1.5);
  if (auto ms = Parser::child(*swarm, "max_speed")) {
    const std::string sp = "swarm.max_speed";
    if (ms->IsSequence()) {
      const Eigen::VectorXd v = P.to_vec(*ms, P.key_line(sp), sp, n);
      for (int i = 0; i < n; ++i) s.swarm.max_speed[i] = v[i];
    } else {
      s.swarm.max_speed.assign(n, P.to_double(*ms, P.key_line(sp), sp));
    }
  }
  P.opt_double(*swarm, "swarm", "max_acc", s.swarm.max_acc);
  P.opt_double(*swarm, "swarm", "body_radius", s.swarm.body_radius);

  // core --------------------------------------------------------------------
  // Default: the smallest max_speed (N = 0 is validate()'s to refuse).
  if (n > 0) s.core.speed = *std::min_element(s.swarm.max_speed.begin(), s.swarm.max_speed.end());
  if (auto core = Parser::child(root, "core")) {
    P.check_map(*core, P.key_line("core"), "core", {"speed", "radius_margin"});
    s.core.speed_given = P.opt_double(*core, "core", "speed", s.core.speed);
    P.opt_double(*core, "core", "radius_margin", s.core.radius_margin);
  }

  // sensor ------------------------------------------------------------------
  if (auto sensor = Parser::child(root, "sensor")) {
    P.check_map(*sensor, P.key_line("sensor"), "sensor", {"fov_deg", "range", "rate_hz", "ray_spacing_cells", "yaw_look_ahead_s", "detect_drones"});
    if (auto fov = Parser::child(*sensor, "fov_deg")) {
      const Vec2 f = as2(P.to_vec(*fov, P.key_line("sensor.fov_deg"), "sensor.fov_deg", 2));
      s.sensor.fov_h_deg = f[0];
      s.sensor.fov_v_deg = f[1];
    }
    P.opt_double(*sensor, "sensor", "range", s.sensor.range);
    P.opt_double(*sensor, "sensor", "rate_hz", s.sensor.rate_hz);
    P.opt_double(*sensor, "sensor", "ray_spacing_cells", s.sensor.ray_spacing_cells);
    P.opt_double(*sensor, "sensor", "yaw_look_ahead_s", s.sensor.yaw_look_ahead_s);
    P.opt_bool(*sensor, "sensor", "detect_drones", s.sensor.detect_drones);
  }

  // comms -------------------------------------------------------------------
  if (auto comms = Parser::child(root, "comms")) {
    P.check_map(*comms, P.key_line("comms"), "comms", {"latency_ms", "drop_rate", "range_m", "clock_skew_ms"});
    P.opt_double(*comms, "comms", "clock_skew_ms", s.comms.clock_skew_ms);
    P.opt_double(*comms, "comms", "latency_ms", s.comms.latency_ms);
    P.opt_double(*comms, "comms", "drop_rate", s.comms.drop_rate);
    double r = 0;
    if (P.opt_double(*comms, "comms", "range_m", r)) s.comms.range_m = r;
  }

  // faults ------------------------------------------------------------------
  if (auto fl = Parser::child(root, "faults")) {
    if (!fl->IsSequence()) P.fail(P.key_line("faults"), "faults", "expected a list of {drone, at, kind}");
    for (std::size_t i = 0; i < fl->size(); ++i) {
      const std::string path = "faults[" + std::to_string(i) + "]";
      const YAML::Node e = (*fl)[i];
      const int line = Parser::line_of(e);
      P.lines[path] = line;
      P.check_map(e, line, path, {"drone", "at", "kind"});
      FaultSpec f;
      const auto d = Parser::child(e, "drone");
      if (!d) P.fail(line, path + ".drone", "missing: which drone fails (0 .. N-1)");
      const long long id = P.to_int(*d, P.key_line(path + ".drone"), path + ".drone");
      // Range of the type here; which drones exist is validate()'s.
      P.check(id >= -1000000 && id <= 1000000, path + ".drone",
              "drone " + std::to_string(id) + " must be a drone index >= 0");
      f.drone = static_cast<int>(id);
      if (!P.opt_double(e, path, "at", f.at)) P.fail(line, path + ".at", "missing: when the drone fails [s]");
      const auto k = Parser::child(e, "kind");
      if (!k) P.fail(line, path + ".kind", "missing: silent or down");
      const std::string kind = P.to_string(*k, P.key_line(path + ".kind"), path + ".kind");
      if (kind == "silent") f.kind = FaultSpec::Kind::kSilent;
      else if (kind == "down") f.kind = FaultSpec::Kind::kDown;
      else P.fail(P.key_line(path + ".kind"), path + ".kind", "unknown kind '" + kind + "' (allowed: silent, down)");
      s.faults.push_back(f);
    }
  }

  // planner -----------------------------------------------------------------
  if (auto pl = Parser::child(root, "planner")) {
    P.check_map(*pl, P.key_line("planner"), "planner",
                {"lambda", "large_obstacle_delta", "deviation_tau", "check_horizon", "speed_allocation",
                 "speed_allocation_start", "large_obstacle_handling", "time_budget_ms", "budget_clock", "profile", "additions",
                 "policy"});
    if (auto lam = Parser::child(*pl, "lambda")) {
      const std::string lp = "planner.lambda";
      P.check_map(*lam, P.key_line(lp), lp, {"smooth", "feasibility", "collision", "swarm", "core"});
      LambdaSpec& L = s.planner.lambda;
      const std::pair<const char*, double*> terms[] = {{"smooth", &L.smooth},
                                                       {"feasibility", &L.feasibility},
                                                       {"collision", &L.collision},
                                                       {"swarm", &L.swarm},
                                                       {"core", &L.core}};
      for (const auto& [key, ptr] : terms) P.opt_double(*lam, lp, key, *ptr);
    }
    PlannerSpec& p = s.planner;
    P.opt_double(*pl, "planner", "large_obstacle_delta", p.large_obstacle_delta);
    P.opt_double(*pl, "planner", "deviation_tau", p.deviation_tau);
    P.opt_double(*pl, "planner", "check_horizon", p.check_horizon);
    P.opt_bool(*pl, "planner", "speed_allocation", p.speed_allocation);
    P.opt_double(*pl, "planner", "speed_allocation_start", p.speed_allocation_start);
    P.opt_bool(*pl, "planner", "large_obstacle_handling", p.large_obstacle_handling);
    P.opt_double(*pl, "planner", "time_budget_ms", p.time_budget_ms);
    if (auto bc = Parser::child(*pl, "budget_clock"))  // the value is checked by validate()
      p.budget_clock = P.to_string(*bc, P.key_line("planner.budget_clock"), "planner.budget_clock");
    if (auto pr = Parser::child(*pl, "profile")) {
      p.profile = P.to_string(*pr, P.key_line("planner.profile"), "planner.profile");
      if (p.profile != "vcore" && p.profile != "paper")
        P.fail(P.key_line("planner.profile"), "planner.profile",
               "unknown profile '" + p.profile + "' (allowed: vcore, paper)");
    }
    if (auto ad = Parser::child(*pl, "additions")) {
      const std::string ap = "planner.additions";
      std::vector<const char*> names;
      for (const auto& sw : agent::addition_switches()) names.push_back(sw.first);
      P.check_map(*ad, P.key_line(ap), ap, names);
      for (auto it = ad->begin(); it != ad->end(); ++it) {
        const YAML::Node k = it->first;
        const std::string key = k.Scalar();
        bool on = true;
        P.opt_bool(*ad, ap, key.c_str(), on);
        p.additions.emplace_back(key, on);
      }
    }
    if (auto po = Parser::child(*pl, "policy")) {
      const std::string pp = "planner.policy";
      std::vector<const char*> names;
      for (const auto& f : agent::policy_fields()) names.push_back(f.name);
      P.check_map(*po, P.key_line(pp), pp, names);
      for (auto it = po->begin(); it != po->end(); ++it) {
        const std::string key = it->first.Scalar();
        double v = 0.0;
        P.opt_double(*po, pp, key.c_str(), v);
        p.policy.emplace_back(key, v);
      }
    }
  }

  // sim (extension) -----------------------------------------------------------
  if (auto sim = Parser::child(root, "sim")) {
    P.check_map(*sim, P.key_line("sim"), "sim", {"dt", "tracking_lag"});
    P.opt_double(*sim, "sim", "dt", s.sim.dt);
    P.opt_double(*sim, "sim", "tracking_lag", s.sim.tracking_lag);
  }
  return s;
}

}  // namespace

Scenario read_scenario(const std::string& yaml_text, const std::string& file_name) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    throw ScenarioError(file_name, e.mark.line + 1, "", "YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(file_name, e.mark.line + 1, "", std::string("YAML error: ") + e.what());
  }
  try {
    return parse_root(root, file_name);
  } catch (const ScenarioError&) {
    throw;
  } catch (const YAML::Exception& e) {  // should not happen; translate anyway
    throw ScenarioError(file_name, e.mark.line + 1, "", std::string("YAML error: ") + e.what());
  }
}

Scenario parse_scenario(const std::string& yaml_text, const std::string& file_name) {
  Scenario s = read_scenario(yaml_text, file_name);
  validate(s);
  return s;
}

Scenario load_scenario(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(path, 0, "", "cannot open the scenario file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_scenario(ss.str(), path);
}

}  // namespace vcore::sim
