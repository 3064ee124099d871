#include "vcore/sim/results.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "vcore/core/error.hpp"

namespace vcore::sim {

namespace {

using Json = nlohmann::ordered_json;

Json num(double x) { return std::isfinite(x) ? Json(x) : Json(nullptr); }

struct Rounder {
  double inv = 0.0;  // 0: no rounding
  double operator()(double x) const { return inv > 0.0 ? std::round(x * inv) / inv : x; }
  Json num(double x) const { return std::isfinite(x) ? Json((*this)(x)) : Json(nullptr); }
  Json vec(const Vec3& v) const { return Json::array({num(v.x()), num(v.y()), num(v.z())}); }
  Json vec2(const Vec2& v) const { return Json::array({num(v.x()), num(v.y())}); }
  Json list(const Vec3List& l) const {
    Json a = Json::array();
    for (const Vec3& v : l) a.push_back(vec(v));
    return a;
  }
  Json list(const std::vector<double>& l) const {
    Json a = Json::array();
    for (double v : l) a.push_back(num(v));
    return a;
  }
};

Json list_exact(const std::vector<double>& l) {
  Json a = Json::array();
  for (double v : l) a.push_back(num(v));
  return a;
}

Json stats_json(const Stats& s, bool with_p99) {
  Json j;
  j["median"] = num(s.median);
  if (with_p99) j["p99"] = num(s.p99);
  j["max"] = num(s.max);
  j["mean"] = num(s.mean);
  j["count"] = s.count;
  return j;
}

Json failure_json(const TrialMetrics& t) {
  return t.success ? Json(nullptr) : Json(to_string(t.failure));
}

std::vector<const TrialMetrics*> by_trial(const std::vector<TrialMetrics>& trials) {
  std::vector<const TrialMetrics*> v;
  for (const TrialMetrics& t : trials) v.push_back(&t);
  std::stable_sort(v.begin(), v.end(), [](const TrialMetrics* a, const TrialMetrics* b) { return a->trial < b->trial; });
  return v;
}

Json run_header(const RunInfo& run) {
  Json j;
  j["scenario"] = run.scenario;
  j["method"] = run.method;
  j["version"] = run.version;
  j["trials"] = run.trials;
  j["seed"] = run.seed;
  j["speed"] = num(run.speed);
  j["profile"] = run.profile;
  j["budget_clock"] = run.budget_clock;
  Json ad = Json::object();
  for (const auto& [name, on] : run.additions) ad[name] = on;
  j["additions"] = ad;
  return j;
}

std::string fmt(double x, int decimals) {
  if (!std::isfinite(x)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, x);
  return buf;
}

/// Speed printed like the paper's tables: one decimal, two when needed (1.0, 1.5, 0.75).
std::string fmt_speed(double v) {
  std::string s = fmt(v, 2);
  if (s.size() > 3 && s.back() == '0' && s[s.size() - 3] == '.') s.pop_back();
  return s;
}

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};

Table make_table(const std::vector<SummaryRow>& rows) {
  std::set<std::string> scenarios;
  bool solution = false;
  for (const SummaryRow& r : rows) {
    scenarios.insert(r.scenario);
    solution = solution || r.summary.solution_ms.count > 0;
  }
  const bool scen = scenarios.size() > 1;
  Table t;
  if (scen) t.header.push_back("scenario");
  for (const char* h : {"method", "speed (m/s)", "traj len (m)", "success (%)", "e_dev (m)", "traj time (s)"})
    t.header.push_back(h);
  if (solution) t.header.push_back("solution (ms)");
  t.header.push_back("n");
  for (const SummaryRow& r : rows) {
    const Summary& s = r.summary;
    std::vector<std::string> c;
    if (scen) c.push_back(r.scenario);
    c.push_back(s.method);
    c.push_back(fmt_speed(s.speed));
    c.push_back(fmt(s.traj_length, 2));
    c.push_back(fmt(100.0 * s.success_rate, 2));
    c.push_back(fmt(s.e_dev, 2));
    c.push_back(fmt(s.traj_time, 2));
    if (solution) c.push_back(fmt(s.solution_ms.median, 2));
    c.push_back(std::to_string(s.successful) + "/" + std::to_string(s.trials));
    t.rows.push_back(std::move(c));
  }
  return t;
}

void write_file(const std::filesystem::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  if (!f) throw Error("cannot open " + p.string() + " for writing");
  f << text;
  f.close();
  if (!f) throw Error("cannot write " + p.string());
}

Json counters_json(const Counters& counters) {
  Json c = Json::object();
  for (const auto& [name, value] : counters) c[name] = value;
  return c;
}

}  // namespace

void ResultsConfig::validate() const {
  require(std::isfinite(series_rounding) && series_rounding >= 0.0, "ResultsConfig.series_rounding",
          series_rounding, "must be >= 0");
}

std::string results_json(const RunInfo& run, const Summary& s, const std::vector<TrialMetrics>& trials) {
  Json j = run_header(run);
  Json sum;
  sum["success_rate"] = s.success_rate;
  sum["successful_trials"] = s.successful;
  sum["traj_length"] = num(s.traj_length);
  sum["e_dev"] = num(s.e_dev);
  sum["e_dev_centroid"] = num(s.e_dev_centroid);
  sum["e_dev_core"] = num(s.e_dev_core);
  sum["traj_time"] = num(s.traj_time);
  sum["replan_ms"] = stats_json(s.replan_ms, true);
  sum["solution_ms"] = stats_json(s.solution_ms, false);
  sum["solution_wall_ms"] = stats_json(s.solution_wall_ms, false);
  sum["max_stall_s"] = stats_json(s.max_stall_s, false);
  sum["failed_replans"] = stats_json(s.failed_replans, false);
  Json fails = Json::object();
  for (const auto& [f, c] : s.failures) fails[to_string(f)] = c;
  sum["failures"] = fails;
  sum["e_dev_per_drone"] = list_exact(s.e_dev_per_drone);
  sum["counters"] = counters_json(s.counters);  // summed over all trials
  if (s.unfaulted_drones > 0)
    sum["unfaulted_arrival_rate"] = static_cast<double>(s.unfaulted_arrived) / s.unfaulted_drones;
  sum["min_obstacle_clearance"] = num(s.min_obstacle_clearance);
  sum["min_inter_drone_distance"] = num(s.min_inter_drone_distance);
  sum["worst_obstacle_clearance"] = num(s.worst_obstacle_clearance);
  sum["worst_inter_drone_distance"] = num(s.worst_inter_drone_distance);
  sum["core_replans"] = num(s.core_replans);
  sum["solution_latency_s"] = num(s.solution_latency_s);
  sum["means_over"] = "successful trials (success_rate and worst_* over all trials; replan_ms and solution_ms "
                      "over every replan / solution of the successful trials; max_stall_s and failed_replans: median and max over "
                      "all trials)";
  j["summary"] = sum;

  Json runs = Json::array();
  for (const TrialMetrics* t : by_trial(trials)) {
    Json r;
    r["trial"] = t->trial;
    r["seed"] = t->seed;
    r["success"] = t->success;
    r["failure"] = failure_json(*t);
    r["traj_length"] = num(t->traj_length);
    r["e_dev"] = num(t->e_dev);
    r["traj_time"] = num(t->traj_time);
    r["core_replans"] = t->core_replans;
    r["max_stall_s"] = num(t->max_stall_s);
    r["failed_replans"] = t->failed_replans;
    r["min_obstacle_clearance"] = num(t->min_obstacle_clearance);
    r["min_inter_drone_distance"] = num(t->min_inter_drone_distance);
    r["e_dev_centroid"] = num(t->e_dev_centroid);
    r["e_dev_core"] = num(t->e_dev_core);
    r["failure_time"] = t->success ? Json(nullptr) : num(t->failure_time);
    r["failure_detail"] = t->success ? Json(nullptr) : Json(t->failure_detail);
    r["method"] = t->method;
    r["speed"] = num(t->speed);
    r["e_dev_per_drone"] = list_exact(t->e_dev_per_drone);
    r["e_dev_centroid_per_drone"] = list_exact(t->e_dev_centroid_per_drone);
    r["e_dev_core_per_drone"] = list_exact(t->e_dev_core_per_drone);
    r["e_dev_core_samples"] = t->e_dev_core_samples;
    r["e_dev_samples"] = t->e_dev_samples;
    r["arrival_time"] = list_exact(t->arrival_time);
    r["replan_ms"] = stats_json(stats_of(t->replan_ms), true);
    r["replan_ms_samples"] = list_exact(t->replan_ms);  // every replan, for pooling across runs
    r["solution_ms"] = list_exact(t->solution_ms);
    r["solution_wall_ms"] = list_exact(t->solution_wall_ms);
    r["solution_chain_ms"] = list_exact(t->solution_chain_ms);
    r["solution_latency_s"] = num(t->solution_latency_s);
    Json faults = Json::array();
    for (const TrialFault& f : t->faults) faults.push_back({{"drone", f.drone}, {"at", f.at}, {"kind", f.kind}});
    r["faults"] = faults;
    r["outcome"] = t->outcome;
    r["clock_offsets_ms"] = Json::array();
    for (double o : t->clock_offsets) r["clock_offsets_ms"].push_back(o * 1e3);
    r["counters"] = counters_json(t->counters);
    runs.push_back(r);
  }
  j["runs"] = runs;
  return j.dump(2) + "\n";
}

std::string series_json(const RunInfo& run, const std::vector<TrialMetrics>& trials, const ResultsConfig& config) {
  config.validate();
  const Rounder rd{config.series_rounding > 0.0 ? 1.0 / config.series_rounding : 0.0};
  Json j = run_header(run);
  j["sample_rate_hz"] = nullptr;
  Json arr = Json::array();
  int written = 0;
  for (const TrialMetrics* t : by_trial(trials)) {
    if (config.max_series_trials >= 0 && written >= config.max_series_trials) break;
    ++written;
    const TrialSeries& se = t->series;
    if (j["sample_rate_hz"].is_null() && se.t.size() >= 2) j["sample_rate_hz"] = 1.0 / (se.t[1] - se.t[0]);
    Json r;
    r["trial"] = t->trial;
    r["seed"] = t->seed;
    r["success"] = t->success;
    r["failure"] = failure_json(*t);
    r["failure_time"] = t->success ? Json(nullptr) : num(t->failure_time);
    r["core_end_time"] = num(se.core_end_time);
    Json w;
    w["bounds"] = {{"min", rd.vec(se.world.bounds_min)}, {"max", rd.vec(se.world.bounds_max)}};
    Json cyl = Json::array();
    for (const PlotCylinder& c : se.world.cylinders)
      cyl.push_back({{"center", rd.vec2(c.center)}, {"radius", rd.num(c.radius)}, {"height", rd.num(c.height)}});
    w["cylinders"] = cyl;
    Json box = Json::array();
    for (const PlotBox& b : se.world.boxes)
      box.push_back({{"center", rd.vec(b.center)}, {"size", rd.vec(b.size)}, {"yaw_deg", rd.num(b.yaw_deg)}});
    w["boxes"] = box;
    r["world"] = w;
    r["goals"] = rd.list(se.goals);
    r["t"] = rd.list(se.t);
    r["reference_core"] = rd.list(se.reference_core);
    r["actual_core"] = se.actual_core.empty() ? Json(nullptr) : rd.list(se.actual_core);
    Json drones = Json::array();
    for (std::size_t i = 0; i < se.position.size(); ++i) {
      Json d;
      d["position"] = rd.list(se.position[i]);
      d["speed"] = rd.list(se.speed[i]);
      d["e_dev"] = rd.list(se.e_dev[i]);
      d["lag"] = rd.list(se.lag[i]);
      drones.push_back(d);
    }
    r["drones"] = drones;
    Json ev = Json::array();
    for (const TrialEvent& e : se.events)
      ev.push_back({{"t", rd.num(e.t)}, {"drone", e.drone}, {"other", e.other}, {"position", rd.vec(e.position)},
                    {"kind", e.kind}});
    r["events"] = ev;
    arr.push_back(r);
  }
  j["series_trials"] = written;
  j["trial_series"] = arr;
  return j.dump() + "\n";
}

std::string format_summary_table(const std::vector<SummaryRow>& rows) {
  const Table t = make_table(rows);
  std::vector<std::size_t> w(t.header.size());
  for (std::size_t c = 0; c < w.size(); ++c) {
    w[c] = t.header[c].size();
    for (const auto& r : t.rows) w[c] = std::max(w[c], r[c].size());
  }
  std::ostringstream os;
  auto line = [&](const std::vector<std::string>& cells) {
    for (std::size_t c = 0; c < cells.size(); ++c) {
      if (c > 0) os << "  ";
      const bool left = t.header[c] == "method" || t.header[c] == "scenario";
      const std::string pad(w[c] - cells[c].size(), ' ');
      os << (left ? cells[c] + pad : pad + cells[c]);
    }
    os << "\n";
  };
  line(t.header);
  std::size_t total = 0;
  for (std::size_t c = 0; c < w.size(); ++c) total += w[c] + (c > 0 ? 2 : 0);
  os << std::string(total, '-') << "\n";
  for (const auto& r : t.rows) line(r);
  return os.str();
}

std::string summary_markdown(const std::vector<SummaryRow>& rows) {
  const Table t = make_table(rows);
  std::ostringstream os;
  os << "# Summary\n\n";
  os << "Means over the successful trials (n = successful/trials); success over all trials.\n\n";
  os << "|";
  for (const auto& h : t.header) os << " " << h << " |";
  os << "\n|";
  for (const auto& h : t.header) os << (h == "method" || h == "scenario" ? " --- |" : " ---: |");
  os << "\n";
  for (const auto& r : t.rows) {
    os << "|";
    for (const auto& c : r) os << " " << c << " |";
    os << "\n";
  }
  os << "\n## Details\n\n";
  os << "| method | speed (m/s) | e_dev core (m) | e_dev centroid (m) | min clearance (m) | min drone dist (m) | core replans | "
        "replan ms median / p99 / max (count) | solution ms CPU median / mean / max (count) | solution ms wall median / mean | "
        "failures |\n";
  os << "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |\n";
  for (const SummaryRow& r : rows) {
    const Summary& s = r.summary;
    std::string fails;
    for (const auto& [f, c] : s.failures) fails += (fails.empty() ? "" : ", ") + std::string(to_string(f)) + " " + std::to_string(c);
    if (fails.empty()) fails = "none";
    os << "| " << s.method << " | " << fmt_speed(s.speed) << " | " << fmt(s.e_dev_core, 2) << " | "
       << fmt(s.e_dev_centroid, 2) << " | "
       << fmt(s.min_obstacle_clearance, 2) << " | " << fmt(s.min_inter_drone_distance, 2) << " | "
       << fmt(s.core_replans, 2) << " | " << fmt(s.replan_ms.median, 3) << " / " << fmt(s.replan_ms.p99, 3) << " / "
       << fmt(s.replan_ms.max, 3) << " (" << s.replan_ms.count << ") | " << fmt(s.solution_ms.median, 3) << " / "
       << fmt(s.solution_ms.mean, 3) << " / " << fmt(s.solution_ms.max, 3) << " (" << s.solution_ms.count << ") | "
       << fmt(s.solution_wall_ms.median, 3) << " / " << fmt(s.solution_wall_ms.mean, 3) << " | " << fails << " |\n";
  }
  return os.str();
}

void write_results(const std::string& dir, const RunInfo& run, const Summary& summary,
                   const std::vector<TrialMetrics>& trials, const ResultsConfig& config) {
  config.validate();
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error("cannot create directory " + dir + ": " + ec.message());
  const std::filesystem::path d(dir);
  write_file(d / "results.json", results_json(run, summary, trials));
  write_file(d / "series.json", series_json(run, trials, config));
  write_file(d / "summary.md", summary_markdown({SummaryRow{run.scenario, summary}}));
}

}  // namespace vcore::sim
