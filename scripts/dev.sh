#!/usr/bin/env bash
# armkit's one entry point for setting up, building and running.
#   scripts/dev.sh main   install what is missing, build, run the main job
#   scripts/dev.sh test   install what is missing, build, run the whole test suite
#   scripts/dev.sh deps   only install the missing Debian packages (a no-op when all are present),
#                         and the viewer's npm packages (web/, from its lockfile) when node is there
#   scripts/dev.sh build  deps, then configure and build (Release, in ./build)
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

test_suite() {
  build
  ctest --test-dir "$build" --output-on-failure -j "$jobs" --timeout 600
}

case "${1:-}" in
  main) main_job ;;
  test) test_suite ;;
  deps) deps; web_deps ;;
  build) build ;;
  *) sed -n '2,8p' "$0" >&2; exit 2 ;;
esac
