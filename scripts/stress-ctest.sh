#!/usr/bin/env bash
# scripts/stress-ctest.sh — runs the test suite (or part of it) several times in a row, in
# parallel and under load, and reports every test that ever failed with how often: a test that
# fails one run in five shows up here, not in CI. Self-contained: it starts the busy CPU loops
# itself, bounds them (never longer than the whole stress run) and stops them by PID, whatever
# happens.
#
# Usage: scripts/stress-ctest.sh [-b BUILD_DIR] [-n RUNS] [-j PARALLEL] [-t SECONDS_PER_RUN]
#                                [--no-load] [-o LOG_DIR] [-- CTEST_ARGS...]
#   defaults: -b build -n 3 -j 1 -t 900, two busy loops, logs in BUILD_DIR/stress/<date-time>
#   e.g. scripts/stress-ctest.sh -n 5 -j 2 --no-load          # the suite 5 times under ctest -j2
#        scripts/stress-ctest.sh -n 3 -j 2 -- -L 'network|safety'
# Exit status 0 only if every run passed. Each run's whole ctest output is kept in LOG_DIR.
set -uo pipefail
build=build runs=3 parallel=1 per_run_s=900 loops=2 log_dir=""
usage="usage: $0 [-b BUILD_DIR] [-n RUNS] [-j PARALLEL] [-t SECONDS_PER_RUN] [--no-load] [-o LOG_DIR] [-- CTEST_ARGS...]"
positive() { [[ $2 =~ ^[1-9][0-9]*$ ]] || { echo "stress: $1 wants a whole number above 0, not '$2'" >&2; exit 2; }; }
while [ $# -gt 0 ]; do
  case $1 in
    -b) build=${2:?$usage}; shift 2 ;;
    -n) positive -n "${2:-}"; runs=$2; shift 2 ;;
    -j) positive -j "${2:-}"; parallel=$2; shift 2 ;;
    -t) positive -t "${2:-}"; per_run_s=$2; shift 2 ;;
    -o) log_dir=${2:?$usage}; shift 2 ;;
    --no-load) loops=0; shift ;;
    -h | --help) echo "$usage"; exit 0 ;;
    --) shift; break ;;
    *) echo "$usage" >&2; exit 2 ;;
  esac
done
[ -f "$build/CTestTestfile.cmake" ] || { echo "stress: no test tree in $build (build it first)" >&2; exit 2; }
[ -n "$log_dir" ] || log_dir="$build/stress/$(date +%Y%m%d-%H%M%S)"
mkdir -p "$log_dir" || exit 2
failed_list="$build/Testing/Temporary/LastTestsFailed.log"

# The loops end by themselves after the longest the whole stress run may take, should this
# script be killed with SIGKILL before its trap can stop them.
bound_s=$((runs * (per_run_s + 30) + 60))
hogs=()
for ((i = 0; i < loops; i++)); do
  timeout "$bound_s" sh -c 'while :; do :; done' &
  hogs+=($!)
done
stop_loops() {
  [ ${#hogs[@]} -eq 0 ] && return
  for pid in "${hogs[@]}"; do kill "$pid" 2>/dev/null; done
  wait "${hogs[@]}" 2>/dev/null
}
trap stop_loops EXIT
trap 'exit 130' INT TERM
echo "stress: $runs run(s) of ctest -j$parallel ${*:-(whole default suite)}, at most ${per_run_s}s each," \
  "$loops busy loop(s)${hogs[*]:+ (PIDs ${hogs[*]})}; logs in $log_dir"

declare -A fail_count=() first_log=()
failed_runs=0 summary=()
for ((r = 1; r <= runs; r++)); do
  log="$log_dir/run-$r.log"
  rm -f "$failed_list"
  start=$(date +%s)
  timeout --kill-after=30 "$per_run_s" \
    ctest --test-dir "$build" --output-on-failure -j "$parallel" "$@" >"$log" 2>&1
  rc=$?
  took=$(($(date +%s) - start))
  totals=$(grep -E '^[0-9]+% tests passed' "$log" | tail -n1)
  if [ $rc -eq 0 ]; then
    summary+=("run $r: passed in ${took}s: ${totals:-no tests ran}")
  else
    failed_runs=$((failed_runs + 1))
    [ $rc -eq 124 ] || [ $rc -eq 137 ] && why="timed out after ${per_run_s}s" || why="failed (exit $rc)"
    summary+=("run $r: $why, ${took}s: ${totals:-no summary} ($log)")
  fi
  # CTest lists the failed tests of the run as "<number>:<name>", one a line.
  if [ -f "$failed_list" ]; then
    while IFS= read -r line; do
      name=${line#*:}
      fail_count[$name]=$((${fail_count[$name]:-0} + 1))
      [ -n "${first_log[$name]:-}" ] || first_log[$name]=$log
    done <"$failed_list"
  fi
  echo "${summary[-1]}"
done
echo "stress: $((runs - failed_runs)) of $runs run(s) passed"
if [ ${#fail_count[@]} -gt 0 ]; then
  echo "stress: tests that failed (runs failed of $runs, test, first failing run's log):"
  for name in "${!fail_count[@]}"; do
    printf '  %d/%d  %s  %s\n' "${fail_count[$name]}" "$runs" "$name" "${first_log[$name]}"
  done | sort -rn
fi
[ $failed_runs -eq 0 ]
