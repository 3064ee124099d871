#pragma once
/// @file log.hpp
/// The library prints nothing. Messages go to a pluggable, levelled sink
/// that is silent by default.
#include <functional>
#include <string>

namespace vcore {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarn = 2, kError = 3, kOff = 4 };

const char* to_string(LogLevel level) noexcept;

/// Receives every message at or above the configured level.
using LogSink = std::function<void(LogLevel, const std::string&)>;

/// Install a sink (empty function = silent) and the minimum level.
/// Not thread-safe with respect to concurrent logging; set it at start-up.
void set_log_sink(LogSink sink, LogLevel min_level = LogLevel::kInfo);

/// True when a message of `level` would reach a sink (check before
/// formatting expensive messages).
bool log_enabled(LogLevel level) noexcept;

/// Send a message to the sink (no-op when silent).
void log(LogLevel level, const std::string& message);

}  // namespace vcore
