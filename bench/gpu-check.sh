#!/usr/bin/env bash
# bench/gpu-check.sh — the GPU figures in one command, for the first machine with a real GPU
# (about 3-5 minutes there): a Release build, the distortion pass's GPU time by timer query at
# 1920x1080 and 2160x1200 (distortion mesh, lens table and one-pass shader, with cv::remap of the
# same mapping beside them), then headless runs of the simulated cell at 75 and 90 Hz with vsync off, printing
# frame time, GPU pass, motion-to-photon and software-added latency percentiles.
#
# Environment: BUILD (build folder, default build-gpu-check), SECONDS_PER_RUN (default 10),
# GPU_CHECK_OUT (JSON and run folders, default $BUILD/gpu-check). Needs scripts/install-deps.sh's
# packages. Headless runs use EGL; on NVIDIA the EGL device platform picks the GPU.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${BUILD:-build-gpu-check}
seconds=${SECONDS_PER_RUN:-10}
out=${GPU_CHECK_OUT:-$build/gpu-check}
launcher=()
if command -v ccache > /dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi

echo "== Release build ($build)"
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" > /dev/null
cmake --build "$build" --target periscope bench_renderer
mkdir -p "$out"

echo "== Distortion pass, GPU time by timer query (gpu_ms), vs cv::remap of the same mapping"
"$build/bench/bench_renderer" \
  --benchmark_filter='BM_GpuDistortion|BM_CvRemapSameMapping' --benchmark_min_time=1 \
  --benchmark_counters_tabular=true \
  --benchmark_out="$out/bench_renderer.json" --benchmark_out_format=json

for hz in 75 90; do
  for size in 1920x1080 2160x1200; do
    w=${size%x*} h=${size#*x}
    dir="$out/run_${hz}hz_${size}"
    rm -rf "$dir"
    echo "== periscope run --headless: ${size} at ${hz} Hz, vsync off, ${seconds} s"
    "$build/app/periscope" \
      --set display.refresh_hz="$hz" --set display.vsync=false \
      --set display.window_width_px="$w" --set display.window_height_px="$h" \
      --set telemetry.directory="\"$dir\"" \
      run --headless --no-audio --engage --seconds "$seconds" 2>&1 |
      grep -E 'periscope run:|stage|frame time|GPU pass|motion-to-photon|software-added|display:|virtual camera:' || true
  done
done
echo "== JSON and telemetry in $out; goals: distortion pass <= 0.3 ms at 1080p, software-added"
echo "   p99 <= one display period + 2 ms (13.3 + 2 ms at 75 Hz, 11.1 + 2 ms at 90 Hz)"
