#!/usr/bin/env bash
# Installs Periscope's build and test dependencies on Debian 12: idempotent, root or sudo.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config clang-format
  # packaging (`cpack -G DEB` reads the binary's libraries with dpkg-shlibdeps and file)
  dpkg-dev file
  # fuzzing the robot-link decoders (libFuzzer)
  clang libclang-rt-14-dev
  # core / app
  libeigen3-dev libspdlog-dev libtomlplusplus-dev libcli11-dev
  # capture (the recorder writes FFV1/Matroska through libavformat directly)
  libopencv-dev libavformat-dev libavcodec-dev libavutil-dev
  # renderer (GLFW window, headless EGL on Mesa, Dear ImGui HUD)
  libglfw3-dev libglew-dev libgl-dev libegl-dev libegl1-mesa-dev libgl1-mesa-dri libimgui-dev
  # glfw3native.h with GLFW_EXPOSE_NATIVE_X11 (the OpenXR GLX binding) includes Xrandr.h and
  # Xrender.h: only Recommends of libglfw3-dev, which --no-install-recommends leaves out
  libxrandr-dev libxrender-dev
  # OpenXR output (the loader; a runtime such as Monado is the headset's own)
  libopenxr-dev libopenxr-loader1
  # audio
  portaudio19-dev libasound2-dev libsndfile1-dev libsamplerate0-dev jackd2 libjack-jackd2-dev
  # network (robot-node streaming: RTP/rtpbin, x264, SRT, Opus; network clock)
  libgstreamer1.0-dev libgstreamer-plugins-base1.0-dev libgstreamer-plugins-bad1.0-dev
  gstreamer1.0-plugins-base gstreamer1.0-plugins-good gstreamer1.0-plugins-bad
  gstreamer1.0-plugins-ugly gstreamer1.0-libav gstreamer1.0-tools
  # robot link
  libprotobuf-dev protobuf-compiler libopenhmd-dev
  # telemetry (run.mcap: zstd chunks, zlib's CRC32)
  libzstd-dev zlib1g-dev
  # e-stop: the stop-input thread's own X connection (teleop/include/teleop/operator_input.h)
  libx11-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev xvfb xauth
  # start-up benchmark reference (bench_startup compares `periscope --version` with it)
  ffmpeg
  # analysis report figures
  gnuplot-nox
  # the independent check of the analysis (scripts/check_analysis.py, a test runs it)
  python3
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q '^install ok installed$'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
  exit 0
fi

as_root=()
[ "$(id -u)" -eq 0 ] || as_root=(sudo)
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" apt-get update -q
"${as_root[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
