#!/usr/bin/env bash
# tests/mcap_reference/read_test_files.sh — every MCAP file test_mcap writes (rotated parts,
# repaired files, fixed-point streams, files stopped by a full disk) read by the MCAP project's
# TypeScript reader: the complete ones with its indexed reader (summary, chunk and message
# indexes, CRCs) and its stream reader; the cut-off ones (a full disk, a kill) are listed as not
# complete and not read. Files the tests damage on purpose are left out by name.
# Usage: read_test_files.sh TEST_MCAP_EXE CACHE_DIR (run_reference_reader.sh fills the cache)
set -euo pipefail
exe=$1
cache=$2
here=$(cd "$(dirname "$0")" && pwd)
if ! command -v node >/dev/null || [ ! -d "$cache/node_modules/@mcap/core" ]; then
  echo "skip: node and the npm cache of mcap_reference_reader are needed"
  exit 77
fi
cp "$here/read_run_mcap.mjs" "$cache/read_run_mcap.mjs"
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
TMPDIR=$scratch PERISCOPE_KEEP_TEST_FILES=1 "$exe" --gtest_filter='McapTelemetry.*:McapWriter.*' \
  >"$scratch/gtest.log" 2>&1 || { cat "$scratch/gtest.log"; exit 1; }
read_ok=0
not_complete=0
while IFS= read -r -d '' f; do
  case "$(basename "$f")" in
    *_mut.mcap | cut_prefix.mcap) continue ;;  # damaged on purpose (McapReader tests)
  esac
  if [ "$(tail -c 8 "$f" | od -An -tx1 | tr -d ' \n')" != "894d434150300d0a" ]; then
    echo "not complete (cut off by the test, by design): ${f#$scratch/}"
    not_complete=$((not_complete + 1))
    continue
  fi
  echo "${f#$scratch/}: $(node "$cache/read_run_mcap.mjs" "$f" '{}' --any)"
  read_ok=$((read_ok + 1))
done < <(find "$scratch" -type f -name '*.mcap' -print0 | sort -z)  # not /dev/full's link
echo "read $read_ok complete files with @mcap/core; $not_complete cut off"
[ "$read_ok" -ge 5 ] || { echo "too few files read"; exit 1; }
