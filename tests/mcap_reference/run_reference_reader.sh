#!/usr/bin/env bash
# tests/mcap_reference/run_reference_reader.sh — a 3 s headless run, its run.mcap read by the
# MCAP project's TypeScript reader. npm installs @mcap/core, @mcap/support and protobufjs into a cache folder in
# the build tree on first use; without npm (or without the registry) the test skips (77) and says
# why. Usage: run_reference_reader.sh PERISCOPE_EXE CACHE_DIR
set -euo pipefail
exe=$1
cache=$2
here=$(cd "$(dirname "$0")" && pwd)
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "skip: node and npm are needed for the MCAP reference reader (@mcap/core from npm)"
  exit 77
fi
if [ ! -d "$cache/node_modules/@mcap/core" ] || [ ! -d "$cache/node_modules/@mcap/support" ] ||
   [ ! -d "$cache/node_modules/protobufjs" ]; then
  mkdir -p "$cache"
  if ! npm install --prefix "$cache" --no-audit --no-fund --silent \
      @mcap/core@2 @mcap/support protobufjs@7 >"$cache/npm.log" 2>&1; then
    echo "skip: npm could not install @mcap/core, @mcap/support and protobufjs (offline?); see $cache/npm.log"
    exit 77
  fi
fi
cp "$here/read_run_mcap.mjs" "$cache/read_run_mcap.mjs"
run=$(mktemp -d)
trap 'rm -rf "$run"' EXIT
"$exe" run --headless --seconds 3 --engage --set audio.enabled=false \
  --set "telemetry.directory=\"$run\"" >"$run.log" 2>&1 || { cat "$run.log"; exit 1; }
rm -f "$run.log"
node "$cache/read_run_mcap.mjs" "$run/run.mcap" \
  '{"/head/pose": 1000, "/robot/target": 500, "/robot/state": 200, "/robot/command": 100, "/display/frame": 1, "/camera/capture": 10, "/tf": 100, "/run/config": 0}'
