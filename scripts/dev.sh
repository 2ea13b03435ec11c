#!/usr/bin/env bash
# armkit's one entry point for setting up, building and running.
#   scripts/dev.sh main   install what is missing, build, run the main job
#   scripts/dev.sh test   install what is missing, build, run the whole test suite
#   scripts/dev.sh deps   only install the missing Debian packages (a no-op when all are present),
#                         and the viewer's npm packages (web/, from its lockfile) when node is there
#   scripts/dev.sh build  deps, then configure and build (Release, in ./build)
#   scripts/dev.sh asan|tsan|fuzz   one of the test command's sanitizer jobs (see test_suite)
# Environment: ARMKIT_BUILD_DIR (default build), ARMKIT_SHARED_DIR (default ../shared), JOBS.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${ARMKIT_BUILD_DIR:-$root/build}
jobs=${JOBS:-$(nproc)}

deps() {
  local missing=()
  while read -r pkg; do
    [[ -z "$pkg" || "$pkg" == \#* ]] && continue
    if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed"; then
      missing+=("$pkg")
    fi
  done < "$root/scripts/debian-packages.txt"
  if [ ${#missing[@]} -eq 0 ]; then return 0; fi
  echo "armkit: installing ${missing[*]}" >&2
  local sudo=""
  [ "$(id -u)" -eq 0 ] || sudo=sudo
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

# The viewer's script (three.js, uPlot, esbuild; playwright-core for the browser tests) from
# web/package-lock.json, when node is there; without node armkit builds and `armkit view` says so.
web_deps() {
  if ! command -v npm >/dev/null; then
    echo "armkit: npm not found: the viewer's script is not built (armkit view needs it)" >&2
    return 0
  fi
  local lock="$root/web/package-lock.json" stamp="$root/web/node_modules/.package-lock.json"
  if [ -f "$stamp" ] && [ "$stamp" -nt "$lock" ]; then return 0; fi
  (cd "$root/web" && npm ci --no-audit --no-fund --loglevel=error)
}

build() {
  deps
  web_deps
  local shared=${ARMKIT_SHARED_DIR:-$root/../shared}
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DARMKIT_SHARED_DIR="$shared" >/dev/null
  cmake --build "$build" -j "$jobs"
}

main_job() {
  build
  local armkit="$build/src/app/armkit"
  # The main job: the reference arm, then a pick-and-place scenario checked, planned, timed,
  # re-validated and executed on the simulated arm (MuJoCo + servo model, hybrid controller).
  "$armkit" model info mega6 --torque-budget
  echo
  "$armkit" plan scenarios/mega6/pick_place.yaml --check
  "$armkit" run scenarios/mega6/pick_place.yaml -o "$build/pick_place.plan.json" \
    --json "$build/pick_place.execution.json" --log "$build/pick_place.execution.csv"
  # The plan and its execution as a page beside the plan (open it in a browser).
  if "$armkit" view "$build/pick_place.plan.json" --execution "$build/pick_place.execution.json" \
    --log "$build/pick_place.execution.csv" -o "$build/pick_place.html" >/dev/null; then
    echo "viewer: $build/pick_place.html"
  else
    echo "viewer: not written (see the message above)"
  fi
}

# The whole test suite, as CI runs it (.ci/run): the Release suite, then the sanitizer jobs
# (docs/reliability.md), each timed: the suite under AddressSanitizer + UBSan (build-asan, clang),
# IK, collision and planning from several threads under ThreadSanitizer (build-tsan), and every
# fuzz target for ARMKIT_FUZZ_SECONDS (default 20) each. ARMKIT_SANITIZERS=0 runs the Release
# suite alone; `dev.sh asan`, `dev.sh tsan` and `dev.sh fuzz` run one job.
test_suite() {
  build
  timed "Release suite" ctest --test-dir "$build" --output-on-failure -j "$jobs" --timeout 600
  if [ "${ARMKIT_SANITIZERS:-1}" != 0 ]; then
    timed "ASan+UBSan suite" asan_suite
    timed "TSan threads test" tsan_test
    timed "fuzz budgets" fuzz_budgets
  fi
}

timed() {  # LABEL COMMAND...: runs the command and says how long it took
  local label=$1 start=$SECONDS
  shift
  "$@"
  echo "armkit: $label: $((SECONDS - start)) s" >&2
}

asan_build=${ARMKIT_ASAN_BUILD_DIR:-$root/build-asan}
tsan_build=${ARMKIT_TSAN_BUILD_DIR:-$root/build-tsan}
sanitizer_files=$root/cmake/sanitizers

# sanitizer_configure DIR CMAKE-OPTIONS...: a clang build folder at -O1 with line tables (for
# readable reports), warnings not errors (the Release build holds them).
sanitizer_configure() {
  deps
  local dir=$1 shared=${ARMKIT_SHARED_DIR:-$root/../shared}
  shift
  cmake -S "$root" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" \
    -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang -DARMKIT_WERROR=OFF \
    -DARMKIT_SHARED_DIR="$shared" "$@" >/dev/null
}

# The suite with -fsanitize=address,undefined (ARMKIT_SANITIZER=asan-ubsan), the fuzz targets in
# the same folder; every report fails its test. The sanitized code runs 5-50x slower, so to keep
# the whole CI run under 45 minutes on 2 cores this job leaves out what the Release suite runs on
# the same code with bigger inputs or other programs: labels export (an installed consumer
# project), shared (the UR5 and Panda jobs of ../shared, minutes each here; mega6 and the unit
# robots take the same code paths), bench (benchmark smoke runs), python and browser (an
# uninstrumented interpreter and browser), the tests that assert a wall-clock budget (planning
# within 1 s) and the kill -9 test (14 whole plans).
asan_timed_tests='Scenario\.EveryShippedMega6ScenarioPlans|PlanningInvalid\.EnclosedGoalTimesOut|cli\.plan_killed_leaves_previous_or_new'
# The build holds what that suite and the fuzz targets run: no Python module and no fk benchmark
# (their tests are left out above), the fuzz targets (coverage on their readers only).
asan_options=(-DARMKIT_SANITIZER=asan-ubsan -DARMKIT_FUZZ=ON -DARMKIT_PYTHON=OFF -DARMKIT_BUILD_BENCH=OFF)
asan_suite() {
  sanitizer_configure "$asan_build" "${asan_options[@]}"
  cmake --build "$asan_build" -j "$jobs"
  asan_env ctest --test-dir "$asan_build" --output-on-failure -j "$jobs" --timeout 900 \
    -LE '^(export|shared|bench|python|browser)$' -E "$asan_timed_tests"
}

asan_env() {
  ASAN_OPTIONS=detect_leaks=1:detect_stack_use_after_return=1:strict_string_checks=1 \
  LSAN_OPTIONS=suppressions=$sanitizer_files/lsan.supp:print_suppressions=0 \
  UBSAN_OPTIONS=suppressions=$sanitizer_files/ubsan.supp:print_stacktrace=1:halt_on_error=1 \
    "$@"
}

# -fsanitize=thread on the libraries the threads test uses, and that test alone.
tsan_test() {
  sanitizer_configure "$tsan_build" -DARMKIT_SANITIZER=tsan -DARMKIT_BUILD_BENCH=OFF \
    -DARMKIT_BUILD_EXAMPLES=OFF -DARMKIT_BUILD_FIRMWARE=OFF -DARMKIT_WITH_SIMAVR=OFF
  cmake --build "$tsan_build" -j "$jobs" --target armkit_threads_tests
  TSAN_OPTIONS="suppressions=$sanitizer_files/tsan.supp halt_on_error=1 second_deadlock_stack=1" \
    "$tsan_build/tests/armkit_threads_tests"
}

# Every fuzz target for ARMKIT_FUZZ_SECONDS, $jobs at a time, from its seeds and kept crash
# inputs; what it finds goes to build-asan/fuzz/artifacts/ (keep a crash input as a regression
# case in fuzz/regressions/TARGET/ once fixed). Any crash, leak, timeout (20 s) or run over 1 GB
# fails the job.
fuzz_budgets() {
  [ -f "$asan_build/fuzz/targets.txt" ] || { sanitizer_configure "$asan_build" "${asan_options[@]}"
    cmake --build "$asan_build" -j "$jobs"; }
  local seconds=${ARMKIT_FUZZ_SECONDS:-20} out=$asan_build/fuzz/artifacts failed=0 t
  mkdir -p "$out"
  local -a running=()
  while read -r t; do
    [ -n "$t" ] || continue
    local dirs=("$asan_build/fuzz/corpus/$t")
    for d in seeds regressions; do [ -d "$root/fuzz/$d/$t" ] && dirs+=("$root/fuzz/$d/$t"); done
    asan_env "$asan_build/fuzz/fuzz_$t" -max_total_time="$seconds" -rss_limit_mb=1024 -timeout=20 \
      -print_final_stats=1 -artifact_prefix="$out/$t-" "${dirs[@]}" >"$out/$t.log" 2>&1 &
    running+=("$!:$t")
    if [ ${#running[@]} -ge "$jobs" ]; then
      wait_fuzzer "${running[0]}" || failed=1
      running=("${running[@]:1}")
    fi
  done <"$asan_build/fuzz/targets.txt"
  for r in "${running[@]}"; do wait_fuzzer "$r" || failed=1; done
  return $failed
}

wait_fuzzer() {  # PID:TARGET
  local pid=${1%%:*} t=${1#*:}
  if wait "$pid"; then
    echo "fuzz $t: $(grep -Eo 'stat::number_of_executed_units: *[0-9]+' "$asan_build/fuzz/artifacts/$t.log" | grep -Eo '[0-9]+$') runs, no finding" >&2
  else
    echo "fuzz $t: FOUND A PROBLEM (log: $asan_build/fuzz/artifacts/$t.log)" >&2
    grep -E "ERROR|SUMMARY|Test unit written" "$asan_build/fuzz/artifacts/$t.log" | head -5 >&2
    return 1
  fi
}

case "${1:-}" in
  main) main_job ;;
  test) test_suite ;;
  asan) asan_suite ;;
  tsan) tsan_test ;;
  fuzz) fuzz_budgets ;;
  deps) deps; web_deps ;;
  build) build ;;
  *) sed -n '2,8p' "$0" >&2; exit 2 ;;
esac
