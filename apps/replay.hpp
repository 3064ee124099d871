#pragma once
// replay.html of `vcore-sim run ... --out DIR` (docs/scenarios.md, "replay.html").
#include <filesystem>
#include <string>

namespace vcore_app {

/// Fills the replay template (scripts/replay.html, installed as
/// <prefix>/share/vcore/replay.html) with DIR/series.json and a summary of
/// each run of DIR/results.json, and writes DIR/replay.html: one file that
/// opens without a network. `body_radius` [m] sizes the drones' discs.
/// @throws std::runtime_error when a file cannot be read or written, or the
/// template has no data placeholder.
void write_replay(const std::filesystem::path& out_dir, const std::filesystem::path& template_path,
                  double body_radius);

/// The template: $VCORE_REPLAY_TEMPLATE if set, else `relpath` relative to
/// the directory `exe_dir` of the program (same place in the build tree and
/// in an installed prefix).
std::filesystem::path replay_template(const std::filesystem::path& exe_dir, const std::string& relpath);

}  // namespace vcore_app
