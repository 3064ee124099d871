#include "vcore/core/log.hpp"

#include <utility>

namespace vcore {
namespace {
struct LogState {
  LogSink sink;
  LogLevel level = LogLevel::kOff;
};
LogState& state() {
  static LogState s;
  return s;
}
}  // namespace

const char* to_string(LogLevel level) noexcept {
  switch (level) {
    case LogLevel::kDebug: return "debug";
    case LogLevel::kInfo: return "info";
    case LogLevel::kWarn: return "warn";
    case LogLevel::kError: return "error";
    case LogLevel::kOff: return "off";
  }
  return "?";
}

void set_log_sink(LogSink sink, LogLevel min_level) {
  state().sink = std::move(sink);
  state().level = state().sink ? min_level : LogLevel::kOff;
}

bool log_enabled(LogLevel level) noexcept {
  return state().sink && level >= state().level && level != LogLevel::kOff;
}

void log(LogLevel level, const std::string& message) {
  if (log_enabled(level)) state().sink(level, message);
}

}  // namespace vcore
