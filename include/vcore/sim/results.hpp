#pragma once
/// @file results.hpp
/// Writing what a run measured (layout: docs/scenarios.md, "Output files"):
///   DIR/results.json  summary + one entry per trial,
///   DIR/series.json   10 Hz plot series, world shapes and events per trial
///                     (read by scripts/plot_results.py),
///   DIR/summary.md    the summary table in markdown,
/// and the printed summary table in the layout of the paper's Table I/II.
///
/// JSON numbers that are not finite (e.g. traj_time of a failed trial, the
/// means of a run without a successful trial) are written as null.
#include <cstdint>
#include <string>
#include <vector>

#include "vcore/sim/metrics.hpp"

namespace vcore::sim {

/// Identification of one run of `vcore-sim run`.
struct RunInfo {
  std::string scenario;    ///< scenario name
  std::string method;      ///< method name
  std::string version;     ///< `git describe` of the program (given by the caller)
  int trials = 0;          ///< trials of the run
  std::uint64_t seed = 0;  ///< base seed (trial k used seed + k)
  double speed = 0.0;      ///< m/s, core speed of the run
  std::string profile = "vcore";  ///< planner.profile of the run
  /// planner.additions switched over the profile (name, on), in file order.
  std::vector<std::pair<std::string, bool>> additions;
  std::string budget_clock = "work";  ///< planner.budget_clock of the run
};

/// How much goes into series.json.
struct ResultsConfig {
  /// The series of the first `max_series_trials` trials (by trial index) are
  /// written; < 0 writes all. 10 Hz x 4 drones x 60 s is about 60 kB a trial.
  int max_series_trials = 100;
  /// m / s: series values are rounded to this step to keep the file small (0: no rounding).
  double series_rounding = 1e-3;
  void validate() const;  ///< @throws ConfigError
};

/// One row of the printed / markdown summary table (one run of the command).
struct SummaryRow {
  std::string scenario;  ///< shown as a column only when rows differ in it
  Summary summary;       ///< method, speed and the figures
};

/// results.json text (pretty, 2-space indent). Runs are sorted by trial index.
std::string results_json(const RunInfo& run, const Summary& summary, const std::vector<TrialMetrics>& trials);

/// series.json text (compact). Layout in docs of write_results.
std::string series_json(const RunInfo& run, const std::vector<TrialMetrics>& trials,
                        const ResultsConfig& config = {});

/// The summary table for the terminal: columns method, speed (m/s), traj len (m),
/// success (%), e_dev (m), traj time (s), n (successful/trials), and solution (ms)
/// when any row has solution samples; a scenario column when the rows' scenarios differ.
std::string format_summary_table(const std::vector<SummaryRow>& rows);

/// summary.md text: the same table in markdown, then failures by reason and
/// replan / solution timing per row.
std::string summary_markdown(const std::vector<SummaryRow>& rows);

/// Write DIR/results.json, DIR/series.json and DIR/summary.md (creates DIR).
/// @throws vcore::Error when a file cannot be written.
void write_results(const std::string& dir, const RunInfo& run, const Summary& summary,
                   const std::vector<TrialMetrics>& trials, const ResultsConfig& config = {});

}  // namespace vcore::sim
