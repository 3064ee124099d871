#pragma once
/// @file error.hpp
/// Errors of the first tier: misuse and invalid configuration, thrown at
/// validation time with a message naming the field and the bad value.
/// The hot loop never throws; it returns a status.
#include <sstream>
#include <stdexcept>
#include <string>

namespace vcore {

/// Base of every exception vcore throws.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

/// A configuration field holds an invalid value.
class ConfigError : public Error {
 public:
  ConfigError(std::string field, const std::string& message)
      : Error(field + ": " + message), field_(std::move(field)) {}
  /// Dotted name of the offending field (e.g. "OptimizerConfig.max_vel").
  const std::string& field() const noexcept { return field_; }

 private:
  std::string field_;
};

/// A call's arguments violate its documented preconditions.
class InvalidArgument : public Error {
 public:
  explicit InvalidArgument(const std::string& what) : Error(what) {}
};

/// A third-party library (NLopt, OctoMap, FCL, yaml-cpp, ...) failed; the
/// original message is kept.
class BackendError : public Error {
 public:
  BackendError(const std::string& backend, const std::string& what)
      : Error(backend + ": " + what) {}
};

namespace detail {
template <class T>
std::string to_text(const T& v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}
}  // namespace detail

/// Throw ConfigError unless `ok`; the message shows the value.
template <class T>
inline void require(bool ok, const char* field, const T& value, const char* rule) {
  if (!ok) throw ConfigError(field, "invalid value " + detail::to_text(value) + " (" + rule + ")");
}

}  // namespace vcore
