#!/usr/bin/env bash
# The unit tests under AddressSanitizer + UndefinedBehaviorSanitizer
# (docs/testing.md, "Sanitizers and fuzzing"). .ci/run calls it after
# scripts/test.sh; run it by hand the same way:
#
#   bash scripts/test-sanitizers.sh            # build-asan/, GCC, -O1 -g
#   VCORE_ASAN_BUILD_DIR=/tmp/asan VCORE_JOBS=2 bash scripts/test-sanitizers.sh
#   bash scripts/test-sanitizers.sh -R Codec   # extra arguments go to ctest
#
# Any sanitizer report aborts the test program, so the test fails and ctest
# prints the report (--output-on-failure).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${VCORE_ASAN_BUILD_DIR:-$here/build-asan}"
jobs="${VCORE_JOBS:-2}"
start=$SECONDS

bash "$here/scripts/install-deps.sh"

launcher=()
# Paths relative to the tree, as scripts/build.sh does, so that clones share the cache.
export CCACHE_BASEDIR="$here"
command -v ccache >/dev/null 2>&1 && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)

# -O1 -g1: fast enough to run the suite; -g1 (line tables) gives every
# frame of a report its file:line at two thirds of -g's compile time
# (VCORE_ASAN_CXXFLAGS="-O1 -g" for a debugger session on a finding).
# No -DNDEBUG: assertions (Eigen's index checks among them) stay on.
# Examples, benchmarks and DDS are off: the examples are flights (see the
# exclusions below), the benchmarks are not tests, and the DDS suites
# launch swarms of processes for minutes.
cmake -S "$here" -B "$build" -G Ninja \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="${VCORE_ASAN_CXXFLAGS:--O1 -g1}" \
  -DVCORE_SANITIZE=address,undefined \
  -DVCORE_BUILD_TESTS=ON -DVCORE_BUILD_EXAMPLES=OFF -DVCORE_BUILD_BENCHMARKS=OFF -DVCORE_BUILD_DDS=OFF \
  "${launcher[@]}"

# Build every executable (the test programs and vcore-sim), not the
# compile-only header checks of tests/headers: scripts/test.sh compiles
# those already and they run nothing a sanitizer could check.
mapfile -t programs < <(ninja -C "$build" -t targets all |
  sed -n 's/^\([^:]*\): CXX_EXECUTABLE_LINKER.*/\1/p' | grep -v '\.cmake$')
if [ ${#programs[@]} -eq 0 ]; then
  echo "test-sanitizers: no executables found in $build" >&2
  exit 1
fi
cmake --build "$build" -j "$jobs" --target "${programs[@]}"
built=$SECONDS
echo "test-sanitizers: configure + build $((built - start)) s"

# Excluded, and why:
# - consumer_find_package: installs this build and builds tests/consumer
#   against it; the consumer is not built with the sanitizer runtime
#   (and scripts/test.sh runs it on the Release build).
# - fresh_clone_self_contained: clones and builds the tree again without
#   sanitizers (a Release build's test; scripts/test.sh runs it).
# - The long flight tests: Seeds/ForestFlight.* (30 forests),
#   Seeds/DenseForestFlight.*, ForestFlightControl.*,
#   DenseForestFlightControl.* (tests/opt/test_forest_flight.cpp) and
#   Geb079Flight.* (tests/opt/test_geb079_flight.cpp), 43 tests. Under
#   ASan + UBSan at -O1 they run 10-16x their Release time (118 s with -j 2,
#   DenseForestFlightControl alone 118 s against 7 s), and their outcome
#   depends on the planner's CPU-time budgets (two dense seeds fail on the
#   budget, with no sanitizer report: docs/testing.md). The same planner
#   code runs under the sanitizers in the shorter flights kept here
#   (AgentFlight.*, AgentStall.*, AgentDelivery.*, LocalPlanner.*, the sim
#   and search suites). To run them on their own: ctest -R with the
#   flight part of the pattern below, in the build folder (docs/testing.md).
# - DdsSwarm.* (process swarms over Cyclone DDS): not built here (DDS off);
#   listed for a build that turns DDS on.
exclude='^(consumer_find_package|fresh_clone_self_contained)$'
exclude+='|^Seeds/(Dense)?ForestFlight\.|^(Dense)?ForestFlightControl\.|^Geb079Flight\.|^DdsSwarm\.'

export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
cd "$build"
status=0
ctest --output-on-failure -j "$jobs" --timeout 900 -E "$exclude" "$@" || status=$?
echo "test-sanitizers: tests $((SECONDS - built)) s, total $((SECONDS - start)) s"
exit $status
