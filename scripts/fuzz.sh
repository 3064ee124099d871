#!/usr/bin/env bash
# Build the libFuzzer harnesses of fuzz/ with Clang (ASan + UBSan) into
# ${VCORE_FUZZ_BUILD_DIR:-build-fuzz}, generate their seeds and run each one
# for a bounded time (docs/testing.md, "Sanitizers and fuzzing").
#
#   bash scripts/fuzz.sh               # 60 s per harness (what .ci/run does)
#   bash scripts/fuzz.sh 600           # 10 minutes per harness
#   bash scripts/fuzz.sh -runs=1000000 # a fixed number of inputs per harness
#   VCORE_FUZZERS=fuzz_scenario bash scripts/fuzz.sh 300   # one harness only
#
# Fails when any harness reports a finding (crash, sanitizer report, broken
# property, timeout, out-of-memory). Findings stay in
# BUILD/fuzz-artifacts/<harness>/ (crash-*, timeout-*, oom-*); reproduce one
# with `BUILD/fuzz/<harness> FILE`. New interesting inputs accumulate in
# BUILD/fuzz-corpus/<harness>/ and are reused by the next run.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${VCORE_FUZZ_BUILD_DIR:-$here/build-fuzz}"
jobs="${VCORE_JOBS:-2}"
limit_arg="${1:-60}"
case "$limit_arg" in
  -runs=*[!0-9]* | -runs=) echo "fuzz.sh: bad argument '$limit_arg'" >&2; exit 2 ;;
  -runs=*) limit=("$limit_arg") ;;
  '' | *[!0-9]*) echo "usage: fuzz.sh [SECONDS_PER_HARNESS | -runs=N]" >&2; exit 2 ;;
  *) limit=(-max_total_time="$limit_arg") ;;
esac
start=$SECONDS

bash "$here/scripts/install-deps.sh"

launcher=()
export CCACHE_BASEDIR="$here"
command -v ccache >/dev/null 2>&1 && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
# Only what the harnesses need: the core, vcore::sim (scenario parsing) and
# fuzz/. -O1 -g1 as in scripts/test-sanitizers.sh (line tables for reports).
cmake -S "$here" -B "$build" -G Ninja \
  -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="${VCORE_FUZZ_CXXFLAGS:--O1 -g1}" \
  -DVCORE_BUILD_FUZZERS=ON -DVCORE_SANITIZE=address,undefined \
  -DVCORE_BUILD_TESTS=OFF -DVCORE_BUILD_EXAMPLES=OFF -DVCORE_BUILD_BENCHMARKS=OFF \
  -DVCORE_BUILD_DDS=OFF -DVCORE_BUILD_OCTOMAP=OFF -DVCORE_BUILD_SIM=ON \
  "${launcher[@]}"
cmake --build "$build" -j "$jobs" --target fuzz_codec fuzz_scenario gen_codec_seeds
echo "fuzz.sh: configure + build $((SECONDS - start)) s"

# Seeds, fresh every run (never committed): real frames from a simulated
# swarm, and the repository's scenario files.
seeds="$build/fuzz-seeds"
rm -rf "$seeds"
mkdir -p "$seeds/fuzz_scenario"
"$build/fuzz/gen_codec_seeds" "$seeds/fuzz_codec"
cp "$here"/scenarios/*.yaml "$here/tests/consumer/tiny.yaml" "$seeds/fuzz_scenario/"
for f in "$here"/tests/cli/*.yaml; do cp "$f" "$seeds/fuzz_scenario/cli-$(basename "$f")"; done

export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"

# Every seed once, without mutation (fuzz/CMakeLists.txt's ctests, ~2 s).
(cd "$build" && ctest --output-on-failure --timeout 300)

# Per harness: longest input (fuzz_scenario skips larger ones too), and the
# time one input may take before it counts as a hang.
declare -A max_len=([fuzz_codec]=4096 [fuzz_scenario]=8192)
declare -A timeout=([fuzz_codec]=10 [fuzz_scenario]=30)
read -r -a harnesses <<<"${VCORE_FUZZERS:-fuzz_codec fuzz_scenario}"
failed=()
for h in "${harnesses[@]}"; do
  corpus="$build/fuzz-corpus/$h"
  artifacts="$build/fuzz-artifacts/$h"
  mkdir -p "$corpus" "$artifacts"
  echo "fuzz.sh: $h ${limit[*]} (corpus $corpus, findings $artifacts)"
  t0=$SECONDS
  status=0
  # The first folder receives new inputs; the seed folder is only read.
  "$build/fuzz/$h" "${limit[@]}" -max_len="${max_len[$h]}" -timeout="${timeout[$h]}" \
    -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$artifacts/" \
    "$corpus" "$seeds/$h" || status=$?
  echo "fuzz.sh: $h exit $status after $((SECONDS - t0)) s"
  [ "$status" -eq 0 ] || failed+=("$h")
done
echo "fuzz.sh: total $((SECONDS - start)) s"
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz.sh: FINDINGS in ${failed[*]}; inputs in $build/fuzz-artifacts/" >&2
  exit 1
fi
