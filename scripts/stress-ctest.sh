#!/usr/bin/env bash
# scripts/stress-ctest.sh — runs the test suite while two busy CPU loops load the machine, to
# catch tests whose timing only holds on an idle one. Self-contained: it starts the loops itself,
# bounds them (never longer than the whole stress run) and stops them by PID, whatever happens.
#
# Usage: scripts/stress-ctest.sh [-b BUILD_DIR] [-n RUNS] [-t SECONDS_PER_RUN] [-- CTEST_ARGS...]
#   defaults: -b build -n 3 -t 900; e.g. scripts/stress-ctest.sh -n 1 -- -L unit
# Exit status 0 only if every run passed; the summary names each run's result and duration.
set -uo pipefail
build=build runs=3 per_run_s=900 loops=2
while [ $# -gt 0 ]; do
  case $1 in
    -b) build=$2; shift 2 ;;
    -n) runs=$2; shift 2 ;;
    -t) per_run_s=$2; shift 2 ;;
    --) shift; break ;;
    *) echo "usage: $0 [-b BUILD_DIR] [-n RUNS] [-t SECONDS_PER_RUN] [-- CTEST_ARGS...]" >&2; exit 2 ;;
  esac
done
[ -f "$build/CTestTestfile.cmake" ] || { echo "stress: no test tree in $build (build it first)" >&2; exit 2; }

# The loops end by themselves after the longest the whole stress run may take, should this
# script be killed with SIGKILL before its trap can stop them.
bound_s=$((runs * per_run_s + 60))
hogs=()
for ((i = 0; i < loops; i++)); do
  timeout "$bound_s" sh -c 'while :; do :; done' &
  hogs+=($!)
done
stop_loops() {
  for pid in "${hogs[@]}"; do kill "$pid" 2>/dev/null; done
  wait "${hogs[@]}" 2>/dev/null
}
trap stop_loops EXIT
trap 'exit 130' INT TERM
echo "stress: $loops busy loops (PIDs ${hogs[*]}), $runs run(s) of ctest, at most ${per_run_s}s each"

failed=0 summary=()
for ((r = 1; r <= runs; r++)); do
  start=$(date +%s)
  timeout --kill-after=30 "$per_run_s" ctest --test-dir "$build" --output-on-failure "$@"
  rc=$?
  took=$(($(date +%s) - start))
  if [ $rc -eq 0 ]; then
    summary+=("run $r: passed in ${took}s")
  else
    failed=$((failed + 1))
    [ $rc -eq 124 ] && why="timed out" || why="failed (exit $rc)"
    summary+=("run $r: $why after ${took}s")
  fi
done
printf 'stress: %s\n' "${summary[@]}"
echo "stress: $((runs - failed)) of $runs run(s) passed under load"
[ $failed -eq 0 ]
