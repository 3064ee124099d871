// libFuzzer harness: sim::parse_scenario() on arbitrary text (scripts/fuzz.sh,
// docs/testing.md). A vcore::Error (ScenarioError and the ConfigErrors of
// the parts it checks) is the documented outcome of a bad file; any other
// exception, a crash or a sanitizer report is a finding. A scenario that
// parses must pass sim::validate() again (parse_scenario ran it).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <typeinfo>

#include "vcore/core/error.hpp"
#include "vcore/sim/scenario.hpp"

namespace {
/// Larger inputs are skipped: the checks of a valid scenario build its
/// world, and scripts/fuzz.sh passes -max_len with the same bound.
constexpr std::size_t kMaxInput = 8192;

[[noreturn]] void unexpected(const char* what, const char* type) {
  std::fprintf(stderr, "fuzz_scenario: unexpected exception %s: %s\n", type, what);
  std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > kMaxInput) return 0;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const vcore::sim::Scenario s = vcore::sim::parse_scenario(text, "fuzz.yaml");
    try {
      vcore::sim::validate(s);
    } catch (const vcore::Error& e) {
      std::fprintf(stderr, "fuzz_scenario: a parsed scenario fails validate(): %s\n", e.what());
      std::abort();
    }
  } catch (const vcore::Error&) {
    // expected for a bad file
  } catch (const std::exception& e) {
    unexpected(e.what(), typeid(e).name());
  } catch (...) {
    unexpected("(not a std::exception)", "...");
  }
  return 0;
}
