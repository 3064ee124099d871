#include "replay.hpp"

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace vcore_app {

namespace {

constexpr const char* kPlaceholder = "@VCORE_REPLAY_DATA@";

std::string read_text(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  if (!f) throw std::runtime_error("cannot read " + p.string());
  std::ostringstream os;
  os << f.rdbuf();
  return os.str();
}

/// JSON text that may sit inside a <script> element: '<' appears only in
/// JSON strings, where \u003c means the same character.
std::string script_safe(const std::string& json) {
  std::string out;
  out.reserve(json.size());
  for (char c : json) {
    if (c == '<') out += "\\u003c";
    else out += c;
  }
  return out;
}

}  // namespace

std::filesystem::path replay_template(const std::filesystem::path& exe_dir, const std::string& relpath) {
  if (const char* env = std::getenv("VCORE_REPLAY_TEMPLATE"); env && *env) return env;
  return (exe_dir / relpath).lexically_normal();
}

void write_replay(const std::filesystem::path& out_dir, const std::filesystem::path& template_path,
                  double body_radius) {
  std::string page = read_text(template_path);
  const auto at = page.find(kPlaceholder);
  if (at == std::string::npos) throw std::runtime_error(template_path.string() + " has no " + kPlaceholder);

  // What the page shows of results.json: each run's outcome and figures
  // (not the per-replan samples, which can be megabytes).
  const nlohmann::json results = nlohmann::json::parse(read_text(out_dir / "results.json"));
  nlohmann::json runs = nlohmann::json::array();
  for (const auto& r : results.at("runs")) {
    nlohmann::json s;
    for (const char* k : {"trial", "seed", "success", "failure", "failure_time", "failure_detail", "traj_length",
                          "e_dev", "traj_time", "outcome", "faults", "arrival_time"})
      if (r.contains(k)) s[k] = r[k];
    runs.push_back(s);
  }
  std::string series = read_text(out_dir / "series.json");
  while (!series.empty() && (series.back() == '\n' || series.back() == '\r')) series.pop_back();
  const std::string data = "{\"body_radius\":" + nlohmann::json(body_radius).dump() + ",\"runs\":" + runs.dump() +
                           ",\"series\":" + series + "}";
  page.replace(at, std::string(kPlaceholder).size(), script_safe(data));

  const std::filesystem::path out = out_dir / "replay.html";
  std::ofstream f(out, std::ios::binary | std::ios::trunc);
  if (!f) throw std::runtime_error("cannot open " + out.string() + " for writing");
  f << page;
  f.close();
  if (!f) throw std::runtime_error("cannot write " + out.string());
}

}  // namespace vcore_app
